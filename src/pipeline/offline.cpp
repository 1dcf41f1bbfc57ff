#include "pipeline/offline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include "body/joint_angles.h"
#include "core/error.h"
#include "core/percentile.h"
#include "core/progress.h"

namespace psp::pipeline {

TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec, bool progress,
                            StartPose start) {
  TrackerState st = make_state(model);
  if (start == StartPose::automatic)
    start = rec.gt_pose.empty() ? StartPose::standing : StartPose::ground_truth;
  if (start == StartPose::ground_truth && rec.gt_pose.empty())
    throw Error("--start gt: the recording has no ground truth");
  if (start == StartPose::ground_truth) {
    const Vec3 xz =
        rec.gt_trans.empty() ? Vec3::Zero() : Vec3(rec.gt_trans[0].x(), 0, rec.gt_trans[0].z());
    tracker_reset(model, st, rec.gt_pose[0].data(), xz);
  } else {
    ImuFrame none;  // an empty recording: no sensor says anything (the N-pose's defaults)
    none.R_mb.fill(Mat3::Constant(std::nan(""))), none.acc_m.fill(Vec3::Zero()),
        none.gyro_m.fill(Vec3::Zero());
    const LocalPose R = start_pose(start, rec.frames.empty() ? none : rec.frames[0]);
    tracker_reset(model, st, R.data());
  }
  TrackResult r;
  body::Motion& m = r.motion;
  m.fps = rec.fps;
  m.shape = model.body().shape;
  m.resize(int(rec.frames.size()));
  std::vector<double> us(rec.frames.size());
  TrackerOutput out;
  std::unique_ptr<Progress> bar;
  if (progress) bar = std::make_unique<Progress>("track", long(rec.frames.size()));
  for (size_t t = 0; t < rec.frames.size(); ++t) {
    const auto t0 = std::chrono::steady_clock::now();
    tracker_step(model, st, rec.frames[t], out);
    us[t] =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    std::copy(out.R_local.begin(), out.R_local.end(), m.frame(int(t)));
    m.root_w[t] = out.root_w;
    r.contact.push_back(out.contact);
    r.grf_w.push_back(out.grf_w);
    if (bar) bar->tick();
  }
  if (bar) bar->done();
  std::tie(r.median_us, r.p99_us) = median_p99(us.begin(), us.end());
  r.nonfinite = st.est.nonfinite;
  r.physics_fallbacks = st.physics_fallbacks;
  return r;
}

std::vector<io::NpyArray> result_extras(const TrackResult& r) {
  return result_extras(r, body::analyse_motion(r.motion));
}

std::vector<io::NpyArray> result_extras(const TrackResult& r, const body::MotionAnalysis& a) {
  std::vector<float> c, g, joints, hip, knee, height, heading;
  for (const auto& x : r.contact) c.insert(c.end(), {float(x[0]), float(x[1])});
  for (const auto& x : r.grf_w)
    for (const Vec3& f : x) g.insert(g.end(), {float(f.x()), float(f.y()), float(f.z())});
  for (size_t t = 0; t < a.joints_w.size(); ++t) {
    for (const Vec3& p : a.joints_w[t])
      joints.insert(joints.end(), {float(p.x()), float(p.y()), float(p.z())});
    hip.insert(hip.end(), {float(a.hip_flexion_deg[t][0]), float(a.hip_flexion_deg[t][1])});
    knee.insert(knee.end(), {float(a.knee_flexion_deg[t][0]), float(a.knee_flexion_deg[t][1])});
    height.push_back(float(a.pelvis_height_m[t]));
    heading.push_back(float(a.pelvis_heading_deg[t]));
  }
  const std::int64_t n = std::int64_t(r.contact.size()), m = std::int64_t(a.joints_w.size());
  return {io::npy_f32("contact", c, {n, 2}),
          io::npy_f32("grf", g, {n, 2, 3}),
          io::npy_f32("joints_w", joints, {m, body::kNumJoints, 3}),
          io::npy_f32("hip_flexion_deg", hip, {m, 2}),
          io::npy_f32("knee_flexion_deg", knee, {m, 2}),
          io::npy_f32("pelvis_height_m", height, {m}),
          io::npy_f32("pelvis_heading_deg", heading, {m})};
}

}  // namespace psp::pipeline
