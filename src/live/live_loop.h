// The live loop (docs/live.md): a sensor source -> frame assembler (60 Hz, holds, drop-outs) ->
// calibration (loaded, or run live with prompts) -> tracker -> VMC / WebSocket outputs and an
// optional session recording. Runs until the source ends, `stop` is set (Ctrl-C) or a limit is
// reached; a status line on stderr; returns a summary. Numerical trouble never stops the loop.
#pragma once

#include <atomic>
#include <cstdio>
#include <optional>
#include <string>

#include "io/bvh.h"
#include "live/frame_assembler.h"
#include "live/live_calibration.h"
#include "live/sensor_source.h"
#include "pipeline/shape_estimate.h"
#include "pipeline/start_pose.h"
#include "pipeline/tracker.h"

namespace psp::live {

struct LiveParams {
  AssemblerParams assembler;
  LiveCalibrationParams calibration;  // for a raw stream without a calibration file
  std::string vmc;                    // "HOST:PORT" to send VMC to; empty: off
  int ws_port = -1;                   // WebSocket port for the viewer; -1 off, 0 any free port
  std::string record_prefix;  // PREFIX.bvh, PREFIX.npz, PREFIX_sensors.npz [, PREFIX_raw.npz]
  body::BodySpec wearer;
  // the pose tracking starts from; automatic: the calibration pose after a live calibration, else
  // standing as the first frame shows it (ground_truth: as automatic, a stream has none)
  pipeline::StartPose start = pipeline::StartPose::automatic;
  io::LengthUnit bvh_unit =
      io::LengthUnit::kCentimetre;  // of PREFIX.bvh           // who is tracked, written into the
                                    // recordings (age < 0: unknown)
  double status_period_s = 1;       // status line period; <= 0: none
  double idle_stop_s = 0;           // stop after this long without any sample; 0: never
  long max_frames = 0;              // stop after this many tracked frames; 0: no limit
  // --height auto: the stature estimated as motion arrives (pipeline/shape_estimate.h); once it is
  // usable (better than the prior), tracking goes on with that body (the template scaled to it),
  // and again whenever the estimate moves by more than its sigma. Null: the body stays.
  const pipeline::ShapeModel* shape = nullptr;
  pipeline::ShapeParams shape_params;
  bool validate(std::string* error) const;
};

/// What the caller shares with a running loop (signal handlers, tests).
struct LiveControl {
  std::atomic<bool> stop{false};
  std::atomic<bool> heading_reset{false};  // re-align headings at the next frame (user in the pose)
  std::atomic<long> frames{0};             // tracked so far
  std::atomic<int> ws_port{0};             // the WebSocket port once listening
};

struct LiveSummary {
  long frames = 0;                    // tracked frames
  long calibration_frames = 0;        // frames spent calibrating
  long held = 0, lost = 0, late = 0;  // site-frames held / lost, samples too late
  long malformed = 0, datagrams = 0, samples = 0, unmapped = 0;
  long nonfinite_out = 0;  // output frames with a non-finite value (must stay 0)
  long physics_fallbacks = 0, nonfinite_in = 0, heading_resets = 0, calibration_retries = 0;
  long vmc_sent = 0, ws_dropped = 0;
  double median_us = 0, p99_us = 0;       // trigger datagram arrival -> outputs sent
  long rss_kb_start = 0, rss_kb_end = 0;  // resident memory once running / at the end
  std::array<SiteStats, kImus> site{};
  std::optional<pipeline::Calibration> calibration;  // the one used
  // --height auto: the last estimate, when (seconds of tracking) the body first switched (-1:
  // never), and how many times (a later estimate that moved by more than its sigma)
  double estimated_height_m = 0, estimated_sigma_m = 0, body_switch_s = -1;
  long body_switches = 0;
};

/// `calibration`: for raw streams (empty: calibrate live, then write it to calibration_out if set).
LiveSummary run_live(const pipeline::TrackerModel& model, SensorSource& source,
                     const SensorMap& map, std::optional<pipeline::Calibration> calibration,
                     const LiveParams& params, LiveControl& control,
                     const std::string& calibration_out = "");

/// Resident set size of this process, kB (from /proc/self/statm).
long resident_kb();

/// Writes a killed session's --record files (PREFIX.bvh, .npz, _sensors.npz; not the raw sensors)
/// from its journal PREFIX.journal; returns the frames recovered. psp::Error naming the file.
long recover_session(const std::string& record_prefix);

}  // namespace psp::live
