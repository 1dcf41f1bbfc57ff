// From irregular, lossy, reordered sensor samples to regular 60 Hz frames of the six sites
// (docs/live.md). Frame k has time t0 + k / fps on the senders' clock; it is emitted as soon as
// every site has a sample within half a frame of it, or once any sample newer than lag_s past it
// has arrived (then the missing sites are held: orientation extrapolated with the last angular
// velocity, acceleration kept, flagged `held`; after max_hold_frames the site is `lost`: last
// orientation, zero acceleration and angular velocity, until it comes back). Constant params,
// a small fixed-size state; nothing is allocated per sample.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "live/sensor_sample.h"
#include "pipeline/calibration.h"

namespace psp::live {

/// Which device feeds each of the six sites (kImuNames order), by device name.
struct SensorMap {
  std::array<std::string, kImus> device{"0", "1", "2", "3", "4", "5"};
};
/// JSON {"left_forearm": "0", ...}: every site once, no device twice; errors name file and field.
SensorMap load_sensor_map(const std::string& path);
void save_sensor_map(const std::string& path, const SensorMap& m);

struct AssemblerParams {
  double fps = 60;
  double lag_s = 0.035;     // wait this long past a frame for late or reordered samples (~2 frames)
  int max_hold_frames = 6;  // extrapolate at most 100 ms, then the site is lost
  // Sample times are seconds on the sender's clock (any epoch). Times that are not finite or
  // beyond +-1e12 s (epoch milli-, micro- or nanoseconds) are refused; a time more than
  // max_jump_s ahead of the stream is dropped unless kRing such samples in a row say the
  // sender's clock really jumped (then the stream restarts). One datagram cannot stall the loop.
  double max_jump_s = 600;
  bool validate(std::string* error) const;
};

enum SiteFlag : std::uint8_t { kFresh = 0, kHeld = 1, kLost = 2 };

struct AssembledFrame {
  long index = 0;
  double t_s = 0;                // frame time, senders' clock
  double trigger_arrival_s = 0;  // arrival of the sample that completed / released it
  bool calibrated = false;       // samples were in M already
  RawImuFrame raw;               // R_IS / acc / gyro per site (R_MB etc. if calibrated)
  std::array<std::uint8_t, kImus> flag{};
};

struct SiteStats {
  long samples = 0, held = 0, lost = 0, late = 0, nonfinite = 0;
};

struct AssemblerState {
  static constexpr int kRing = 16;
  struct Site {
    std::array<SensorSample, kRing> ring;
    int count = 0, head = 0;  // ring of the newest samples
    bool have = false;        // a sample was ever used
    int missing = 0;          // consecutive frames without a fresh sample
    Quat q_last = Quat::Identity();
    Vec3 acc_last = Vec3::Zero(), gyro_last = Vec3::Zero();
    double t_last = 0;
    AccKind acc_kind = AccKind::specific_force_s;
    bool calibrated = false;
    SiteStats stats;
  };
  std::array<Site, kImus> site;
  std::vector<int> site_of_device;  // -1: not mapped (sized at start-up)
  bool started = false;
  long next_index = 0;
  double t0 = 0, newest_t = -1e300, newest_arrival = 0;
  long late = 0, unmapped = 0;
  long bad_time = 0;        // samples refused for their time (max_jump_s)
  int jumped_in_a_row = 0;  // consecutive samples far ahead of the stream
};

class SensorSource;
/// Resolves the map against the source's device names; call again when device_count() grows
/// (SlimeVR trackers connecting). Throws if the map names a device twice.
void assembler_bind(AssemblerState& s, const SensorMap& map, const SensorSource& source);
void assembler_push(const AssemblerParams& p, AssemblerState& s, const SensorSample& x);
/// True if a frame is ready (written to out). Each call advances at most one frame: a caller
/// loops while it returns true, and the number of frames per push is bounded by the rings.
bool assembler_next(const AssemblerParams& p, AssemblerState& s, AssembledFrame& out);

}  // namespace psp::live
