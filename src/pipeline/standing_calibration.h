// Calibration without a T-pose or an alignment pose (issue 15): the wearer stands (N-pose, arms
// down; or T-pose), then walks. For sensors that share one world frame I (9-axis fusion, or a
// vendor's orientations):
//   tilt     gravity in I from the accelerometers while standing (mean of R_IS a_S over sensors);
//   heading  from the first metres of walking: each shank swings about the body's left-right axis
//            (the principal horizontal axis of its angular velocity), its fastest turns are the
//            forward swings, about the body's right (-x), so left = -that, forward = left x up;
//            or from the pelvis sensor: a stated sensor axis points forward;
//   offsets  R_SB = (R_MI R_IS)^T R_MB(pose), as in the T-pose calibration (calibration.h).
// The result is checked before it is used: gravity up in every calibrated sensor, every segment
// heading the way the wearer walks, the two shanks' swing axes agreeing, the shanks vertical in
// any later standing. A failed check refuses the calibration with the reason (a world alignment
// 162 deg wrong cannot pass: the pelvis would face away from the walk).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "pipeline/calibration.h"

namespace psp::pipeline {

enum class HeadingFrom { walking, pelvis };

struct StandingCalibrationParams {
  bool npose = true;  // the standing pose: N-pose (arms down), else T-pose
  HeadingFrom heading = HeadingFrom::walking;
  Vec3 pelvis_forward_s = -Vec3::UnitZ();  // heading from the pelvis: its axis pointing forward
                                           // (-z: a sensor flat on the lower back, z out of it)
  double max_motion_deg = 8;               // stillness while standing (CalibrationParams' rule)
  double walk_rad_s = 1.5;         // a shank turning faster is walking (swing peaks 4-8 rad/s)
  double walk_s = 6;               // the first seconds of walking give the heading
  double max_gravity_deg = 10;     // gravity in each calibrated sensor within this of M's up
  double max_heading_deg = 45;     // each segment's mean heading in the walk vs its direction
  double max_swing_axes_deg = 30;  // the two shanks' swing axes
  double max_shank_tilt_deg = 15;  // shanks in later standing, from vertical
  bool validate(std::string* error) const;
};

struct StandingCalibrationReport {
  int stand_begin = 0, stand_end = 0;  // frames of the standing pose
  Stillness still;                     // the least still sensor's
  std::string least_still;             // its name
  int walk_begin = -1, walk_end = -1;  // the walk that gave (or checked) the heading; -1: none
  double swing_axes_deg = -1;          // angle between the shanks' swing axes (-1: not measured)
  std::vector<std::string> notes;      // checks made, checks that could not be made
  std::vector<std::string> problems;   // failed checks (empty: plausible)
};

/// The first still stretch (every present sensor's angular speed below 0.5 rad/s) of at least
/// min_s seconds, up to max_s long; {-1, -1} if there is none.
std::pair<int, int> find_standing(const std::vector<RawImuFrame>& frames, double fps,
                                  double min_s = 1, double max_s = 3);

/// Calibrates from the standing frames [s0, s1) and the walk after them. Sensors with NaN data
/// are left at identity. Throws psp::Error when the standing is not still, no sensor is present
/// or the heading cannot be found; fills `report` (checks that failed: report->problems; the
/// caller refuses such a calibration unless forced).
Calibration calibrate_standing(const std::vector<RawImuFrame>& frames, double fps, int s0, int s1,
                               const StandingCalibrationParams& params,
                               StandingCalibrationReport* report);

}  // namespace psp::pipeline
