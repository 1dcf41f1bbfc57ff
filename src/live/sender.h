// `psp send`: streams a recording in the native protocol (or as six emulated SlimeVR trackers)
// with optional packet loss, arrival jitter (which reorders datagrams) and sensor drop-outs, for
// demos and the loopback tests of `psp live`.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "io/imu_recording.h"

namespace psp::live {

struct DropSpec {
  int site = 0;           // 0-5 (kImuNames)
  double t0 = 0, t1 = 0;  // seconds of the recording
};
/// "SENSOR:T0:T1" with SENSOR a site name or index; throws psp::Error naming the option.
DropSpec parse_drop(const std::string& text);

struct SendParams {
  double loss = 0;       // probability that a datagram is lost
  double jitter_ms = 0;  // each datagram is delayed by U(0, jitter): larger than a frame reorders
  std::vector<DropSpec> drops;
  double speed = 1;        // 1 = real rate; 4 = four times faster
  bool per_sample = true;  // one datagram per sensor sample (else one per frame of six)
  unsigned seed = 1;
  long max_frames = 0;     // 0: the whole recording
  int repeat = 1;          // send it this many times back to back, time running on (soak tests)
  double lead_in_s = 0.2;  // wait before the first datagram (lets the receiver start)
  bool validate(std::string* error) const;
};

struct SendSummary {
  long frames = 0, datagrams = 0, lost = 0, dropped_samples = 0;
  double seconds = 0;
};

/// `to`: "udp:HOST:PORT" (native) or "slimevr:HOST:PORT" (calibrated recordings: the trackers'
/// frame is M, mounted along the bones). Stops early when *stop becomes true.
SendSummary send_recording(const io::ImuRecording& rec, const std::string& to, const SendParams& p,
                           const std::atomic<bool>* stop = nullptr);

}  // namespace psp::live
