// A motion on the 24-joint skeleton: per-frame local rotations and the root (pelvis) position.
#pragma once

#include <vector>

#include "body/skeleton.h"

namespace psp::body {

struct Motion {
  double fps = 60.0;
  BodyShape shape = template_body();  // the body the motion was made for (bone offsets, floor)
  std::vector<Mat3> R_local;          // (n_frames * 24) R_parent,joint; frame-major
  std::vector<Vec3> root_w;           // (n_frames) world pelvis position, metres

  int n_frames() const { return int(root_w.size()); }
  double duration() const { return n_frames() > 0 ? (n_frames() - 1) / fps : 0.0; }
  void resize(int n) {
    R_local.assign(size_t(n) * kNumJoints, Mat3::Identity());
    root_w.assign(size_t(n), Vec3::Zero());
  }
  Mat3* frame(int f) { return R_local.data() + size_t(f) * kNumJoints; }
  const Mat3* frame(int f) const { return R_local.data() + size_t(f) * kNumJoints; }
};

/// Resampling parameters.
struct ResampleParams {
  double fps = 60.0;  // output rate; the project runs at 60 Hz inside
};

/// Resamples to params.fps: slerp for rotations, Catmull-Rom (C1) for the root translation.
/// Frame times are k / fps from the first frame; the last output frame is within the clip.
Motion resample(const Motion& in, const ResampleParams& params);

}  // namespace psp::body
