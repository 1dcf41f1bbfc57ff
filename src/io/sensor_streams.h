// Raw sensor streams as vendors record them (any rate, any units, issue 15): the checks that catch
// broken or mislabelled channels before anything is tracked, unit detection, and resampling to
// PSP's 60 Hz (anti-aliased for accelerations, angular velocities and magnetic field, slerp for
// orientations). The importers (psp import) fill SensorStreams from their layouts.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/rotation.h"

namespace psp::io {

/// One physical sensor as recorded. Vector channels are empty or one value per time.
struct SensorStream {
  std::string name;         // the vendor's sensor name
  std::vector<double> t_s;  // sample times, s
  std::vector<Vec3> acc;    // accelerometer (specific force) in the sensor frame S
  std::vector<Vec3> gyro;   // angular velocity in S
  std::vector<Vec3> mag;    // magnetic field in S, any unit
  std::vector<Quat> q;      // orientation R_IS (w, x, y, z), when the vendor fused one
};

enum class AccUnit { unknown, g, m_s2 };
enum class GyroUnit { unknown, deg_s, rad_s };
const char* unit_name(AccUnit u);
const char* unit_name(GyroUnit u);
/// A unit's spelling (column maps, BIDS channel lists): g, m/s^2 (m/s2, m s-2); deg/s (dps, deg
/// s-1, °/s), rad/s (rad s-1). False for anything else (the caller says what it accepts).
bool parse_unit(std::string_view text, AccUnit* out);
bool parse_unit(std::string_view text, GyroUnit* out);

/// The accelerometer's unit from its magnitude: a worn sensor reads gravity on average, so the
/// median magnitude is ~1 in g and ~9.81 in m/s^2; unknown when it is neither (broken channel).
AccUnit detect_acc_unit(const SensorStream& s);
/// The gyroscope's unit from the accelerometer: over short quasi-static windows the gravity
/// direction turns by at most the integrated angular speed, so a gyro in deg/s read as rad/s
/// integrates ~57x more rotation than gravity shows (ratio < 0.1); unknown without motion.
/// `acc_unit` scales the accelerometer (detect_acc_unit).
GyroUnit detect_gyro_unit(const SensorStream& s, AccUnit acc_unit);

/// A problem with one channel of one sensor. Fatal ones stop an import unless forced.
struct StreamIssue {
  std::string sensor, channel, problem;
  bool fatal = true;
  std::string message() const;  // "SENSOR: CHANNEL: problem"
};
struct StreamCheckParams {
  double max_nan_run_s = 0.5;   // longer runs of NaN samples are an issue (shorter: held)
  double clip_fraction = 0.01;  // this share of samples at the channel's extreme = clipped
  AccUnit declared_acc = AccUnit::unknown;  // what the file says (unknown: not said)
  GyroUnit declared_gyro = GyroUnit::unknown;
};
/// Time going back or standing still, channels that copy another, flat or clipped channels, long
/// NaN runs, units that contradict the data (a still accelerometer must read ~9.81 m/s^2 or ~1 g).
std::vector<StreamIssue> check_stream(const SensorStream& s, const StreamCheckParams& p = {});

/// Converts to SI in place: acc to m/s^2, gyro to rad/s.
void to_si(SensorStream& s, AccUnit acc, GyroUnit gyro);

/// The stream at `fps` over [first, last] sample time: vector channels through a Hann-windowed
/// sinc low-pass at 0.4 fps (kernel regression, so uneven sample times are fine) when the input is
/// faster than 1.2 fps, else Catmull-Rom interpolation; orientations by slerp. NaN samples are
/// left out of the filter; an output time with no finite input near it is NaN.
SensorStream resample_stream(const SensorStream& s, double fps);
/// The same on a given grid start..end (several sensors on one clock: their common span).
SensorStream resample_stream(const SensorStream& s, double fps, double t_start, double t_end);

/// The median sample rate of a stream, Hz (0 with fewer than 2 samples).
double median_rate(const SensorStream& s);

}  // namespace psp::io
