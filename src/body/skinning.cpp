#include "body/skinning.h"

namespace psp::body {

void skin_vertices(const std::vector<Vec3>& rest, const SkinWeights& skin,
                   const std::array<Vec3, kNumJoints>& J_rest, const FkFrame& posed,
                   std::vector<Vec3>& out) {
  // per joint: v' = R v + t with t = J' - R J
  std::array<Vec3, kNumJoints> t;
  for (int j = 0; j < kNumJoints; ++j)
    t[size_t(j)] = posed.p_wj[size_t(j)] - posed.R_wj[size_t(j)] * J_rest[size_t(j)];
  out.resize(rest.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    Vec3 acc = Vec3::Zero();
    for (int k = 0; k < 4; ++k) {
      const double w = skin.weight[i][size_t(k)];
      if (w == 0.0) continue;
      const int j = skin.joint[i][size_t(k)];
      acc += w * (posed.R_wj[size_t(j)] * rest[i] + t[size_t(j)]);
    }
    out[i] = acc;
  }
}

void pose_mesh(const BodyModel& body, const Mat3* R_local, const Vec3& root_w,
               std::vector<Vec3>& out) {
  FkFrame fk;
  forward_kinematics(body.shape, R_local, root_w, fk);
  skin_vertices(body.mesh.rest, body.mesh.skin, body.shape.rest_positions(), fk, out);
}

}  // namespace psp::body
