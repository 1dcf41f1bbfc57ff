#include "pipeline/offline.h"

#include <algorithm>
#include <chrono>
#include <tuple>

#include "core/error.h"
#include "core/percentile.h"
#include "core/progress.h"

namespace psp::pipeline {

TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec, bool progress,
                            bool from_gt) {
  TrackerState st = make_state(model);
  const Mat3* first = rec.gt_pose.empty() || !from_gt ? nullptr : rec.gt_pose[0].data();
  const Vec3 xz = rec.gt_trans.empty() || !from_gt
                      ? Vec3::Zero()
                      : Vec3(rec.gt_trans[0].x(), 0, rec.gt_trans[0].z());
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
  std::vector<float> c, g;
  for (const auto& x : r.contact) c.insert(c.end(), {float(x[0]), float(x[1])});
  for (const auto& x : r.grf_w)
    for (const Vec3& f : x) g.insert(g.end(), {float(f.x()), float(f.y()), float(f.z())});
  const std::int64_t n = std::int64_t(r.contact.size());
  return {io::npy_f32("contact", c, {n, 2}), io::npy_f32("grf", g, {n, 2, 3})};
}

}  // namespace psp::pipeline
