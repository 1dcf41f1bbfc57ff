#include "pipeline/offline.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"
#include "core/progress.h"

namespace psp::pipeline {

BodySpec body_for(const io::ImuRecording& rec, double height_m, double age, char sex) {
  BodySpec s;
  s.height_m = height_m > 0 ? height_m : rec.height_m;
  if (!(s.height_m > 0)) throw Error("--height: required (the recording does not say how tall its wearer is)");
  s.age = height_m > 0 ? age : rec.age;
  s.sex = height_m > 0 ? (sex ? sex : 'm') : (rec.sex ? rec.sex : 'm');
  return s;
}

TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec, bool progress, bool from_gt) {
  TrackerState st = make_state(model);
  const Mat3* first = rec.gt_pose.empty() || !from_gt ? nullptr : rec.gt_pose[0].data();
  const Vec3 xz = rec.gt_trans.empty() || !from_gt ? Vec3::Zero() : Vec3(rec.gt_trans[0].x(), 0, rec.gt_trans[0].z());
  tracker_reset(model, st, first, xz);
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
    us[t] = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    std::copy(out.R_local.begin(), out.R_local.end(), m.frame(int(t)));
    m.root_w[t] = out.root_w;
    r.contact.push_back(out.contact);
    r.grf_w.push_back(out.grf_w);
    if (bar) bar->tick();
  }
  if (bar) bar->done();
  std::sort(us.begin(), us.end());
  r.median_us = us[us.size() / 2];
  r.p99_us = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  r.nonfinite = st.est.nonfinite;
  r.physics_fallbacks = st.physics_fallbacks;
  if (!rec.gt_pose.empty()) {
    std::vector<eval::Pose> pred(rec.frames.size());
    for (size_t t = 0; t < pred.size(); ++t) std::copy(m.frame(int(t)), m.frame(int(t)) + body::kNumJoints, pred[t].begin());
    r.pose = eval::pose_errors(model.body().shape, pred, rec.gt_pose, rec.fps);
  }
  if (!rec.gt_trans.empty()) r.translation = eval::translation_errors(m.root_w, rec.gt_trans);
  return r;
}

void write_smpl_npz(const std::string& path, const body::Motion& m, const TrackerBody& b, const BodySpec& spec,
                    std::vector<io::NpyArray> extra) {
  const std::int64_t n = m.n_frames();
  std::vector<float> poses, trans, bl(b.b.begin(), b.b.end());
  poses.reserve(size_t(n) * 72), trans.reserve(size_t(n) * 3);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < body::kNumJoints; ++j) {
      const Vec3 w = so3_log(m.R_local[size_t(t) * body::kNumJoints + size_t(j)]);
      poses.insert(poses.end(), {float(w.x()), float(w.y()), float(w.z())});
    }
    const Vec3& r = m.root_w[size_t(t)];
    trans.insert(trans.end(), {float(r.x()), float(r.y()), float(r.z())});
  }
  std::vector<io::NpyArray> arrays = {io::npy_f32("poses", poses, {n, 72}), io::npy_f32("trans", trans, {n, 3}),
                                      // AMASS's layout: a 0-d rate, gender as a string, betas (a placeholder:
                                      // PSP fits no SMPL shape, the body is in height / bone_lengths)
                                      io::npy_f32("mocap_framerate", {float(m.fps)}, {}),
                                      io::npy_f32("betas", std::vector<float>(16, 0.f), {16}),
                                      io::npy_f32("height", {float(b.shape.height)}, {1}), io::npy_f32("bone_lengths", bl, {23}),
                                      io::npy_f32("age", {float(spec.age)}, {1}),
                                      io::npy_str("gender", spec.sex == 'f' ? "female" : spec.sex == 'm' ? "male" : "neutral"),
                                      io::npy_u8("up_axis", {std::uint8_t('y')}, {1})};
  for (auto& e : extra) arrays.push_back(std::move(e));
  io::write_npz(path, arrays);
}

std::vector<io::NpyArray> result_extras(const TrackResult& r) {
  std::vector<float> c, g;
  for (const auto& x : r.contact) c.insert(c.end(), {float(x[0]), float(x[1])});
  for (const auto& x : r.grf_w)
    for (const Vec3& f : x) g.insert(g.end(), {float(f.x()), float(f.y()), float(f.z())});
  const std::int64_t n = std::int64_t(r.contact.size());
  return {io::npy_f32("contact", c, {n, 2}), io::npy_f32("grf", g, {n, 2, 3})};
}

}  // namespace psp::pipeline
