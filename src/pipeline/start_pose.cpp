#include "pipeline/start_pose.h"

#include "core/error.h"
#include "pipeline/calibration.h"

namespace psp::pipeline {

StartPose parse_start_pose(const std::string& n) {
  if (n == "auto") return StartPose::automatic;
  if (n == "gt") return StartPose::ground_truth;
  if (n == "tpose") return StartPose::tpose;
  if (n == "npose") return StartPose::npose;
  if (n == "standing") return StartPose::standing;
  throw Error("--start " + n + ": auto, gt, tpose, npose or standing");
}

const char* start_pose_name(StartPose s) {
  switch (s) {
    case StartPose::automatic:
      return "auto";
    case StartPose::ground_truth:
      return "gt";
    case StartPose::tpose:
      return "tpose";
    case StartPose::npose:
      return "npose";
    default:
      return "standing";
  }
}

LocalPose npose() {
  LocalPose R;
  R.fill(Mat3::Identity());
  // the collars and the spine are at rest, so the shoulder's local rotation is the forearm's
  R[body::kLShoulder] = calibration_pose_bone(0, true);
  R[body::kRShoulder] = calibration_pose_bone(1, true);
  return R;
}

LocalPose standing_pose(const ImuFrame& f) {
  LocalPose R = npose();
  auto usable = [&](int i) { return f.R_mb[size_t(i)].allFinite(); };
  const Mat3 root = usable(kRootImu) ? f.R_mb[kRootImu] : Mat3::Identity();
  R[body::kPelvis] = root;
  // spine, collars and elbows at rest: a bone's global rotation is root * its local one
  if (usable(0)) R[body::kLShoulder] = root.transpose() * f.R_mb[0];
  if (usable(1)) R[body::kRShoulder] = root.transpose() * f.R_mb[1];
  if (usable(4)) R[body::kHead] = root.transpose() * f.R_mb[4];
  return R;
}

LocalPose start_pose(StartPose s, const ImuFrame& first) {
  switch (s) {
    case StartPose::tpose: {
      LocalPose R;
      R.fill(Mat3::Identity());
      return R;
    }
    case StartPose::npose:
      return npose();
    case StartPose::standing:
      return standing_pose(first);
    default:
      throw Error("start pose: auto and gt need the recording (track_recording)");
  }
}

}  // namespace psp::pipeline
