#include "synth/contact_translation.h"

#include <algorithm>

#include "body/kinematics.h"
#include "core/error.h"
#include "core/field_check.h"

namespace psp::synth {

using namespace body;

bool ContactParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(move_threshold > 0 && move_threshold < 0.1, "move_threshold", move_threshold,
            "in (0, 0.1) m")
      .need(height_threshold > 0 && height_threshold < 0.5, "height_threshold", height_threshold,
            "in (0, 0.5) m")
      .ok();
}

ContactTranslation contact_translation(const Motion& gt, const BodyShape& target,
                                       const ContactParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("contact translation: " + err);
  const int n = gt.n_frames();
  ContactTranslation out;
  out.root_w.resize(size_t(n));
  out.contact.resize(size_t(n));
  if (n == 0) return out;

  // ground truth: contacts; target: foot points relative to the root
  std::vector<std::array<Vec3, 4>> gt_pts(static_cast<size_t>(n)), rel(static_cast<size_t>(n));
  FkFrame fk;
  for (int t = 0; t < n; ++t) {
    forward_kinematics(gt.shape, gt.frame(t), gt.root_w[size_t(t)], fk);
    gt_pts[size_t(t)] = foot_points_w(gt.shape, fk);
    forward_kinematics(target, gt.frame(t), Vec3::Zero(), fk);
    rel[size_t(t)] = foot_points_w(target, fk);
  }
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 4; ++k) {
      const Vec3& q = gt_pts[size_t(t)][size_t(k)];
      const bool slow = t > 0 ? (q - gt_pts[size_t(t - 1)][size_t(k)]).norm() < p.move_threshold
                              : (n > 1 && (gt_pts[1][size_t(k)] - q).norm() < p.move_threshold);
      out.contact[size_t(t)][size_t(k)] = slow && q.y() < p.height_threshold;
    }

  // frame 0: the ground-truth horizontal position scaled by leg length, the feet on the floor
  const double s = leg_length(target) / leg_length(gt.shape);
  auto lowest = [&](int t, const Vec3& root) {
    double lo = 1e9;
    for (const Vec3& r : rel[size_t(t)]) lo = std::min(lo, root.y() + r.y());
    return lo;
  };
  Vec3 root = gt.root_w[0] * s;
  root.y() -= lowest(0, root);
  std::array<int, 4> run{};  // frames each point has been in contact
  for (int t = 0; t < n; ++t) {
    const auto& c = out.contact[size_t(t)];
    if (t > 0) {
      // the anchor: the point in contact in both frames the longest
      int anchor = -1;
      for (int k = 0; k < 4; ++k)
        if (c[size_t(k)] && out.contact[size_t(t - 1)][size_t(k)] &&
            (anchor < 0 || run[size_t(k)] > run[size_t(anchor)]))
          anchor = k;
      if (anchor >= 0) {  // Eqs. 2-3: keep the contact point where it is
        root -= rel[size_t(t)][size_t(anchor)] - rel[size_t(t - 1)][size_t(anchor)];
        double lo = 1e9;  // contact points on the floor
        for (int k = 0; k < 4; ++k)
          if (c[size_t(k)]) lo = std::min(lo, root.y() + rel[size_t(t)][size_t(k)].y());
        root.y() -= lo;
      } else {  // Eq. 4: the ground-truth translation change
        root += gt.root_w[size_t(t)] - gt.root_w[size_t(t - 1)];
      }
    }
    for (int k = 0; k < 4; ++k) run[size_t(k)] = c[size_t(k)] ? run[size_t(k)] + 1 : 0;
    // never below the floor
    const double lo = lowest(t, root);
    if (lo < -1e-9) {
      root.y() -= lo;
      ++out.lifted_frames;
    }
    out.root_w[size_t(t)] = root;
  }
  return out;
}

Motion replay_on_body(const Motion& gt, const BodyShape& target, const ContactParams& p,
                      ContactTranslation* info) {
  ContactTranslation ct = contact_translation(gt, target, p);
  Motion m = gt;
  m.shape = target;
  m.root_w = ct.root_w;
  if (info) *info = std::move(ct);
  return m;
}

}  // namespace psp::synth
