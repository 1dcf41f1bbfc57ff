#include "body/body_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "body/skinning.h"
#include "core/error.h"

namespace psp::body {

namespace {

constexpr double kDm = 0.1;  // metres per decimetre (the base mesh unit)

// the game-engine bone whose head is each PSP joint
const char* kBoneOfJoint[kNumJoints] = {
    "pelvis",     "thigh_l",    "thigh_r",    "spine_01", "calf_l",      "calf_r",
    "spine_02",   "foot_l",     "foot_r",     "spine_03", "ball_l",      "ball_r",
    "neck_01",    "clavicle_l", "clavicle_r", "head",     "upperarm_l",  "upperarm_r",
    "lowerarm_l", "lowerarm_r", "hand_l",     "hand_r",   "middle_01_l", "middle_01_r"};

}  // namespace

const char* mpfb2_bone_of_joint(int j) { return kBoneOfJoint[j]; }

int joint_of_mpfb2_bone(const std::string& bone) {
  for (int j = 0; j < kNumJoints; ++j)
    if (bone == kBoneOfJoint[j]) return j;
  if (bone == "Root") return kPelvis;
  // finger bones move with the PSP hand joint (as SMPL's L_Hand / R_Hand)
  for (const char* f : {"thumb", "index", "middle", "ring", "pinky"})
    if (bone.rfind(f, 0) == 0) return bone.back() == 'l' ? kLHand : kRHand;
  return -1;
}

bool BodyParams::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(age_years >= 1 && age_years <= 90))
    return fail(fmt::format("age {} y is outside 1..90 (MPFB2's range)", age_years));
  if (sex != 'f' && sex != 'm') return fail(fmt::format("sex '{}' is not f or m", sex));
  if (height_cm != 0 && !(height_cm >= 50 && height_cm <= 250))
    return fail(fmt::format("height {} cm is outside 50..250", height_cm));
  if (weight_kg != 0 && !(weight_kg >= 3 && weight_kg <= 250))
    return fail(fmt::format("weight {} kg is outside 3..250", weight_kg));
  for (auto [name, v] :
       {std::pair{"muscle", muscle}, {"weight", weight}, {"proportions", proportions}})
    if (!(v >= 0 && v <= 1)) return fail(fmt::format("{} slider {} is outside 0..1", name, v));
  return true;
}

double measure_head_height(const BodyModel& m) {
  double chin = 1e9, top = -1e9;
  for (size_t i = 0; i < m.mesh.rest.size(); ++i) {
    const Vec3& v = m.mesh.rest[i];
    top = std::max(top, v.y());
    if (m.mesh.skin.joint[i][0] == kHead && m.mesh.skin.weight[i][0] > 0.9 &&
        std::abs(v.x()) < 0.02 && v.z() > 0)
      chin = std::min(chin, v.y());
  }
  return top - chin;
}

double mesh_volume(const std::vector<Vec3>& v, const std::vector<std::array<int, 4>>& faces) {
  double six_v = 0;
  for (const auto& f : faces) {
    six_v += v[size_t(f[0])].dot(v[size_t(f[1])].cross(v[size_t(f[2])]));
    if (f[3] != f[2]) six_v += v[size_t(f[0])].dot(v[size_t(f[2])].cross(v[size_t(f[3])]));
  }
  return std::abs(six_v) / 6.0;
}

double measure_stature(const std::vector<Vec3>& v) {
  double lo = 1e9, hi = -1e9;
  for (const Vec3& p : v) {
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  return hi - lo;
}

namespace {

Vec3 place(const BonePlacement& p, const std::vector<Vec3>& v_dm) {
  Vec3 c = Vec3::Zero();
  for (int i : p.vertices) c += v_dm[size_t(i)];
  return c / double(p.vertices.size());
}

// rest joint positions (metres) of the morphed mesh, from the rig's bone heads
std::array<Vec3, kNumJoints> place_joints(const Mpfb2Assets& a, const std::vector<Vec3>& v_dm) {
  std::array<Vec3, kNumJoints> J;
  for (int j = 0; j < kNumJoints; ++j) {
    auto it = std::find_if(a.bones.begin(), a.bones.end(),
                           [&](const RigBone& b) { return b.name == kBoneOfJoint[j]; });
    if (it == a.bones.end()) throw Error(a.dir + ": rig has no bone " + kBoneOfJoint[j]);
    J[size_t(j)] = place(it->head, v_dm) * kDm;
  }
  return J;
}

// the 53 bones' weights summed per PSP joint; the 4 largest kept and renormalised
SkinWeights fold_weights(const Mpfb2Assets& a) {
  const int n = a.n_body_vertices;
  std::vector<std::array<double, kNumJoints>> acc(static_cast<size_t>(n));
  for (auto& r : acc) r.fill(0.0);
  for (const auto& [bone, list] : a.weights) {
    const int j = joint_of_mpfb2_bone(bone);
    if (j < 0) continue;
    for (const auto& [v, w] : list)
      if (v < n) acc[size_t(v)][size_t(j)] += w;
  }
  SkinWeights s;
  s.joint.resize(size_t(n));
  s.weight.resize(size_t(n));
  for (int i = 0; i < n; ++i) {
    std::array<int, kNumJoints> order;
    for (int j = 0; j < kNumJoints; ++j) order[size_t(j)] = j;
    std::partial_sort(order.begin(), order.begin() + 4, order.end(), [&](int x, int y) {
      return acc[size_t(i)][size_t(x)] > acc[size_t(i)][size_t(y)];
    });
    double sum = 0;
    for (int k = 0; k < 4; ++k) sum += acc[size_t(i)][size_t(order[size_t(k)])];
    for (int k = 0; k < 4; ++k) {
      s.joint[size_t(i)][size_t(k)] = order[size_t(k)];
      s.weight[size_t(i)][size_t(k)] =
          sum > 0 ? acc[size_t(i)][size_t(order[size_t(k)])] / sum : (k == 0 ? 1.0 : 0.0);
    }
    if (sum <= 0) s.joint[size_t(i)][0] = kPelvis;  // unweighted vertex: rides on the pelvis
  }
  return s;
}

// global rotations that take the MPFB2 rest (arms down, legs apart) to the PSP T-pose: upper
// arms, forearms and hands along +-x, the hip-ankle line vertical in the frontal plane with the
// feet kept flat; everything else keeps its rest orientation
std::array<Mat3, kNumJoints> tpose_rotations(const std::array<Vec3, kNumJoints>& J) {
  std::array<Mat3, kNumJoints> G;
  G.fill(Mat3::Identity());
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const int hip = side ? kRHip : kLHip, knee = side ? kRKnee : kLKnee,
              ankle = side ? kRAnkle : kLAnkle;
    const Vec3 leg = J[size_t(ankle)] - J[size_t(hip)];
    const double phi = std::atan2(leg.x(), -leg.y());  // frontal-plane lean of the leg
    G[size_t(hip)] = G[size_t(knee)] = axis_rotation(2, -phi);
    // arm chain: each segment swung onto the lateral axis
    const int sh = side ? kRShoulder : kLShoulder, el = side ? kRElbow : kLElbow;
    const int wr = side ? kRWrist : kLWrist, hd = side ? kRHand : kLHand;
    const Vec3 lateral(sx, 0, 0);
    G[size_t(sh)] = rotation_between(J[size_t(el)] - J[size_t(sh)], lateral);
    G[size_t(el)] =
        rotation_between(G[size_t(sh)] * (J[size_t(wr)] - J[size_t(el)]), lateral) * G[size_t(sh)];
    G[size_t(wr)] =
        rotation_between(G[size_t(el)] * (J[size_t(hd)] - J[size_t(wr)]), lateral) * G[size_t(el)];
    G[size_t(hd)] = G[size_t(wr)];
  }
  return G;
}

struct Posed {
  std::vector<Vec3> verts;         // metres, T-pose, soles on y = 0, pelvis at x = z = 0
  std::array<Vec3, kNumJoints> J;  // T-pose joints, same frame
};

Posed make_tposed(const Mpfb2Assets& a, const MacroSliders& s, const SkinWeights& skin) {
  const std::vector<Vec3> v_dm = morph_vertices(a, s);
  const std::array<Vec3, kNumJoints> J = place_joints(a, v_dm);
  std::vector<Vec3> rest(static_cast<size_t>(a.n_body_vertices));
  for (int i = 0; i < a.n_body_vertices; ++i) rest[size_t(i)] = v_dm[size_t(i)] * kDm;
  // posed joints by FK of the T-pose rotations over the rest offsets
  FkFrame fk;
  fk.R_wj = tpose_rotations(J);
  fk.p_wj[0] = J[0];
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kParents[size_t(j)];
    fk.p_wj[size_t(j)] = fk.p_wj[size_t(p)] + fk.R_wj[size_t(p)] * (J[size_t(j)] - J[size_t(p)]);
  }
  Posed out;
  skin_vertices(rest, skin, J, fk, out.verts);
  double floor = 1e9;
  for (const Vec3& v : out.verts) floor = std::min(floor, v.y());
  const Vec3 shift(-fk.p_wj[0].x(), -floor, -fk.p_wj[0].z());
  for (Vec3& v : out.verts) v += shift;
  for (int j = 0; j < kNumJoints; ++j) out.J[size_t(j)] = fk.p_wj[size_t(j)] + shift;
  return out;
}

void scale_posed(Posed& p, double k) {
  for (Vec3& v : p.verts) v = Vec3(v.x() * k, v.y() * k, v.z() * k);
  for (Vec3& j : p.J) j *= k;
}

BodyShape shape_from(const Posed& p, const std::string& name) {
  BodyShape s;
  s.name = name;
  s.offsets[0] = p.J[0];
  for (int j = 1; j < kNumJoints; ++j)
    s.offsets[size_t(j)] = p.J[size_t(j)] - p.J[size_t(kParents[size_t(j)])];
  const double stature = measure_stature(p.verts);
  for (int side = 0; side < 2; ++side) {
    const int ankle = side ? kRAnkle : kLAnkle, foot = side ? kRFoot : kLFoot;
    const Vec3& A = p.J[size_t(ankle)];
    // heel: the rearmost sole vertex (within 2 cm of the floor) under this ankle
    double zmin = A.z();
    for (const Vec3& v : p.verts)
      if (v.y() < 0.02 && std::abs(v.x() - A.x()) < 0.06 && v.z() < zmin) zmin = v.z();
    s.feet[size_t(side)].heel_j = Vec3(0, -A.y(), zmin - A.z());
    s.feet[size_t(side)].toe_j = Vec3(0, -p.J[size_t(foot)].y(), 0);
  }
  s.head_top = stature - p.J[kHead].y();
  s.height = stature;
  return s;
}

}  // namespace

BodyModel build_body(const Mpfb2Assets& a, const BodyParams& params) {
  std::string err;
  if (!params.validate(&err)) throw Error("body: " + err);
  BodyModel m;
  m.params = params;
  m.sliders.gender = params.sex == 'm' ? 1.0 : 0.0;
  m.sliders.age = age_slider_from_years(params.age_years);
  m.sliders.muscle = params.muscle;
  m.sliders.weight = params.weight;
  m.sliders.proportions = params.proportions;
  const SkinWeights skin = fold_weights(a);

  // the height slider first (bisection: stature grows with it), then the residual by scaling
  auto at_height = [&](MacroSliders& sl, double& residual) {
    residual = 1.0;
    if (params.height_cm <= 0) return make_tposed(a, sl, skin);
    const double want = params.height_cm / 100.0;
    auto stature_at = [&](double h) {
      MacroSliders t = sl;
      t.height = h;
      return measure_stature(make_tposed(a, t, skin).verts);
    };
    double lo = 0, hi = 1;
    if (stature_at(lo) >= want)
      hi = lo;
    else if (stature_at(hi) <= want)
      lo = hi;
    else
      for (int it = 0; it < 30; ++it) {
        const double mid = 0.5 * (lo + hi);
        (stature_at(mid) < want ? lo : hi) = mid;
      }
    sl.height = 0.5 * (lo + hi);
    Posed q = make_tposed(a, sl, skin);
    residual = want / measure_stature(q.verts);
    scale_posed(q, residual);
    return q;
  };
  Posed p;
  if (params.weight_kg > 0) {
    // the weight slider by bisection on the enclosed mass, the height re-met at each step
    double lo = 0, hi = 1;
    for (int it = 0; it < 25; ++it) {
      MacroSliders t = m.sliders;
      t.weight = 0.5 * (lo + hi);
      double r;
      const Posed q = at_height(t, r);
      (kBodyDensity * mesh_volume(q.verts, a.body_faces) < params.weight_kg ? lo : hi) = t.weight;
    }
    m.sliders.weight = 0.5 * (lo + hi);
  }
  p = at_height(m.sliders, m.residual_scale);
  m.shape = shape_from(p, fmt::format("mpfb2-{}-{:g}y-{:.0f}cm", params.sex, params.age_years,
                                      100 * measure_stature(p.verts)));
  m.mesh.rest = std::move(p.verts);
  m.mesh.faces = a.body_faces;
  m.mesh.skin = skin;
  return m;
}

}  // namespace psp::body
