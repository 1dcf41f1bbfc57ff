#include "retarget/retarget.h"

#include <algorithm>
#include <cmath>

#include "body/kinematics.h"
#include "core/error.h"

namespace psp::retarget {

using namespace io;  // the source skeletons and file readers

using namespace body;

bool RetargetParams::validate(std::string* error) const {
  if (!(floor_hold_s >= 0 && floor_hold_s <= 10)) {
    if (error) *error = "floor_hold_s must be in [0, 10] seconds";
    return false;
  }
  return true;
}

namespace {

constexpr double kRad2Deg = 180.0 / M_PI;

bool is_branch(int j) { return j == kPelvis || j == kSpine3; }

std::vector<int> children_of(int j) {
  std::vector<int> c;
  for (int k = 1; k < kNumJoints; ++k)
    if (kParents[size_t(k)] == j) c.push_back(k);
  return c;
}

// The constant part of the retargeting, built once per clip.
struct Plan {
  std::array<int, kNumJoints> src{};     // source joint per PSP joint (-1 unmapped)
  std::array<int, kNumJoints> aim{};     // PSP joint whose direction j follows (-1: none)
  std::array<int, kNumJoints> anchor{};  // leaves: mapped ancestor they rotate with (-1)
  std::array<Vec3, kNumJoints> d{};      // unit rest aim direction in j's frame (= world at rest)
  std::array<Mat3, kNumJoints> C{};      // R_w = G_src * C before the swing fix
  std::array<Vec3, kNumJoints> leaf_axis{};  // leaves: the bone their twist is about (unit, rest)
  std::array<std::vector<int>, kNumJoints> frame_joints;  // branch joints: Kabsch targets
  std::array<Vec3, kNumJoints> P{};                       // PSP rest positions
};

// a leaf's bone: towards its first PSP child at rest (a Bandai wrist: the hand), else its own
Vec3 leaf_axis(const Plan& pl, int j) {
  for (int k = 1; k < kNumJoints; ++k)
    if (kParents[size_t(k)] == j) return (pl.P[size_t(k)] - pl.P[size_t(j)]).normalized();
  return j > 0 ? Vec3((pl.P[size_t(j)] - pl.P[size_t(kParents[size_t(j)])]).normalized())
               : Vec3::Zero();
}

int first_mapped_down(const Plan& pl, int j) {
  std::vector<int> c = children_of(j);
  while (c.size() == 1) {
    if (pl.src[size_t(c[0])] >= 0) return c[0];
    c = children_of(c[0]);
  }
  return -1;
}

// frame-defining joints of the two branching joints: their children (rigid with them) when
// those span a frame in the source; otherwise one level further (CMU ASF puts the clavicles and
// the neck at one point, so Spine3 takes the shoulders instead)
std::vector<int> frame_joints_of(const Plan& pl, int j, const std::vector<Vec3>& p_rest) {
  const std::vector<std::vector<int>> sets =
      j == kPelvis ? std::vector<std::vector<int>>{{kLHip, kRHip, kSpine1},
                                                   {kLHip, kRHip, kSpine2},
                                                   {kLHip, kRHip, kSpine3}}
                   : std::vector<std::vector<int>>{{kNeck, kLCollar, kRCollar},
                                                   {kNeck, kLShoulder, kRShoulder},
                                                   {kHead, kLShoulder, kRShoulder}};
  const Vec3& pj = p_rest[size_t(pl.src[size_t(j)])];
  for (const auto& set : sets) {
    std::vector<int> out;
    std::vector<Vec3> v, u;  // source and PSP rest directions
    for (int k : set) {
      if (pl.src[size_t(k)] < 0) continue;
      const Vec3 d = p_rest[size_t(pl.src[size_t(k)])] - pj, e = pl.P[size_t(k)] - pl.P[size_t(j)];
      if (d.norm() < 1e-6 || e.norm() < 1e-6) continue;
      out.push_back(k);
      v.push_back(d.normalized());
      u.push_back(e.normalized());
    }
    // the vectors must span a plane on both skeletons: the template's hips lie almost on its
    // pelvis' lateral axis, so hips alone (an ASF root, whose first spine joint starts at the
    // root) leave the pitch to noise: HDM05 and CMU-prediction pelvises came out pitched back
    // 75-90 deg. The sine of the angle measures that, not the angle.
    auto spread = [](const std::vector<Vec3>& w) {
      double m = 0;
      for (size_t a = 0; a < w.size(); ++a)
        for (size_t b = a + 1; b < w.size(); ++b) m = std::max(m, w[a].cross(w[b]).norm());
      return m;
    };
    const double min_spread = std::sin((j == kPelvis ? 20 : 8) * M_PI / 180);
    if (out.size() >= 2 && std::min(spread(v), spread(u)) > min_spread) return out;
  }
  return {};
}

Mat3 kabsch_frame(const Plan& pl, int j, const std::vector<Vec3>& p_src, const Vec3& p_j,
                  bool source_to_target) {
  Vec3 a[3], b[3];
  double w[3];
  int n = 0;
  for (int k : pl.frame_joints[size_t(j)]) {
    const Vec3 vt = pl.P[size_t(k)] - pl.P[size_t(j)];
    const Vec3 vs = p_src[size_t(pl.src[size_t(k)])] - p_j;
    if (vs.norm() < 1e-6 || vt.norm() < 1e-6) continue;
    a[n] = source_to_target ? vs.normalized() : vt.normalized();
    b[n] = source_to_target ? vt.normalized() : vs.normalized();
    w[n] = 1.0;
    ++n;
  }
  if (n == 0) return Mat3::Identity();
  return kabsch(a, b, w, n);
}

Plan make_plan(const SourceMotion& src, const JointMap& map, const BodyShape& target,
               const RetargetParams& params) {
  Plan pl;
  pl.src = map.source;
  pl.P = target.rest_positions();
  // source rest: identity rotations, or a chosen frame (e.g. a T-pose)
  std::vector<Mat3> G_rest;
  std::vector<Vec3> p_rest;
  if (params.rest_frame >= 0) {
    if (params.rest_frame >= src.n_frames) throw Error("rest frame beyond the clip");
    source_fk(src, params.rest_frame, G_rest, p_rest);
  } else {
    source_rest_fk(src.skeleton, p_rest);
    G_rest.assign(size_t(src.skeleton.size()), Mat3::Identity());
  }
  std::array<Mat3, kNumJoints> W;  // source rest -> PSP rest alignment per mapped joint
  W.fill(Mat3::Identity());
  for (int j = 0; j < kNumJoints; ++j) {
    pl.aim[size_t(j)] = pl.anchor[size_t(j)] = -1;
    const int s = pl.src[size_t(j)];
    if (s < 0) continue;
    if (is_branch(j)) {
      pl.frame_joints[size_t(j)] = frame_joints_of(pl, j, p_rest);
      W[size_t(j)] = kabsch_frame(pl, j, p_rest, p_rest[size_t(s)], true);
      pl.C[size_t(j)] = (W[size_t(j)] * G_rest[size_t(s)]).transpose();
      continue;
    }
    const int a = first_mapped_down(pl, j);
    const Vec3 ds =
        a >= 0 ? Vec3(p_rest[size_t(pl.src[size_t(a)])] - p_rest[size_t(s)]) : Vec3::Zero();
    if (a >= 0 && ds.norm() > 1e-9) {
      pl.aim[size_t(j)] = a;
      pl.d[size_t(j)] = (pl.P[size_t(a)] - pl.P[size_t(j)]).normalized();
      W[size_t(j)] = rotation_between(ds, pl.d[size_t(j)]);
    } else {  // a leaf: rotate with the nearest mapped ancestor
      int anc = kParents[size_t(j)];
      while (anc >= 0 && pl.src[size_t(anc)] < 0) anc = kParents[size_t(anc)];
      pl.anchor[size_t(j)] = anc;
      if (anc >= 0) W[size_t(j)] = W[size_t(anc)];
      pl.leaf_axis[size_t(j)] = leaf_axis(pl, j);
    }
    pl.C[size_t(j)] = (W[size_t(j)] * G_rest[size_t(s)]).transpose();
  }
  return pl;
}

// world rotations of all PSP joints at one source frame
void solve_frame(const Plan& pl, const std::vector<Mat3>& G, const std::vector<Vec3>& p,
                 Mat3* R_w) {
  for (int j = 0; j < kNumJoints; ++j) {
    const int s = pl.src[size_t(j)];
    if (s < 0) {
      R_w[j] = j == 0 ? Mat3::Identity() : R_w[kParents[size_t(j)]];
      continue;
    }
    if (is_branch(j)) {
      R_w[j] = kabsch_frame(pl, j, p, p[size_t(s)], false);
      continue;
    }
    const Mat3 Q = G[size_t(s)] * pl.C[size_t(j)];
    const int a = pl.aim[size_t(j)];
    if (a < 0) {
      R_w[j] = Q;
      continue;
    }
    const Vec3 want = p[size_t(pl.src[size_t(a)])] - p[size_t(s)];
    R_w[j] = want.norm() > 1e-9 ? Mat3(rotation_between(Q * pl.d[size_t(j)], want) * Q) : Q;
  }
}

// ---- step 3: anatomical twist ------------------------------------------------------------

struct HingeRule {
  int joint;   // the bone whose twist is fixed
  int bone_a;  // hinge normal = dir(bone_a) x dir(bone_b)
  int bone_b;
  Vec3 axis;  // where the normal must point in the joint frame; zero: as in the PSP rest
};

// knee flexion moves the shank back: (down) x (down, back) = +x for both legs; elbow flexion
// brings the forearm forward: -y left, +y right. Knees and elbows are straight at rest, so their
// axes are fixed here; the ankle's comes from the rest shank and foot directions.
const HingeRule kHinges[] = {
    {kLHip, kLHip, kLKnee, Vec3::UnitX()},
    {kRHip, kRHip, kRKnee, Vec3::UnitX()},
    {kLKnee, kLHip, kLKnee, Vec3::UnitX()},
    {kRKnee, kRHip, kRKnee, Vec3::UnitX()},
    {kLAnkle, kLKnee, kLAnkle, Vec3::Zero()},
    {kRAnkle, kRKnee, kRAnkle, Vec3::Zero()},
    {kLShoulder, kLShoulder, kLElbow, -Vec3::UnitY()},
    {kRShoulder, kRShoulder, kRElbow, Vec3::UnitY()},
    {kLElbow, kLShoulder, kLElbow, -Vec3::UnitY()},
    {kRElbow, kRShoulder, kRElbow, Vec3::UnitY()},
};

// signed angle of v about unit axis d from reference r (both projected on the plane of d)
double angle_about(const Vec3& r, const Vec3& v, const Vec3& d) {
  const Vec3 rp = r - r.dot(d) * d, vp = v - v.dot(d) * d;
  return std::atan2(d.dot(rp.cross(vp)), rp.dot(vp));
}

double hinge_twist(const Plan& pl, const HingeRule& h, const std::vector<Mat3>& R_all, int n,
                   int min_frames, bool* fixed) {
  const int j = h.joint;
  *fixed = false;
  if (pl.aim[size_t(h.bone_a)] < 0 || pl.aim[size_t(h.bone_b)] < 0 || pl.aim[size_t(j)] < 0)
    return 0.0;
  const Vec3 axis =
      h.axis.norm() > 0 ? h.axis : Vec3(pl.d[size_t(h.bone_a)].cross(pl.d[size_t(h.bone_b)]));
  if (axis.norm() < 1e-6) return 0.0;
  double sx = 0, sy = 0, wsum = 0;
  int used = 0;
  for (int t = 0; t < n; ++t) {
    const Mat3* R = R_all.data() + size_t(t) * kNumJoints;
    const Vec3 nw =
        (R[h.bone_a] * pl.d[size_t(h.bone_a)]).cross(R[h.bone_b] * pl.d[size_t(h.bone_b)]);
    // sin of the bend: straight limbs say nothing, and below ~30 deg the carrying angle of an
    // elbow or a knee's valgus can point the normal anywhere (HDM05 hanging arms came out
    // twisted by 174 deg with an 11.5 deg limit)
    const double w = nw.norm();
    if (w < 0.5) continue;
    ++used;
    const double phi = angle_about(axis, R[j].transpose() * nw, pl.d[size_t(j)]);
    sx += w * std::cos(phi);
    sy += w * std::sin(phi);
    wsum += w;
  }
  *fixed = wsum >= 3.0 && used >= min_frames;
  return *fixed ? std::atan2(sy, sx) : 0.0;
}

// the bone a joint's twist is about: its aim direction, or a leaf's bone
const Vec3& twist_axis(const Plan& pl, int j) {
  return pl.aim[size_t(j)] >= 0 ? pl.d[size_t(j)] : pl.leaf_axis[size_t(j)];
}

double mean_zero_twist(const Plan& pl, int j, const std::vector<Mat3>& R_all, int n) {
  const Vec3& d = twist_axis(pl, j);
  if (d.norm() < 0.5) return 0.0;
  const int p = kParents[size_t(j)];
  double sx = 0, sy = 0;
  for (int t = 0; t < n; ++t) {
    const Mat3* R = R_all.data() + size_t(t) * kNumJoints;
    const double tw = twist_angle(R[p].transpose() * R[j], d);
    sx += std::cos(tw);
    sy += std::sin(tw);
  }
  return n > 0 ? -std::atan2(sy, sx) : 0.0;
}

void apply_twist(const Plan& pl, int j, double tau, std::vector<Mat3>& R_all, int n) {
  const Mat3 T = Eigen::AngleAxisd(tau, twist_axis(pl, j)).toRotationMatrix();
  for (int t = 0; t < n; ++t) {
    Mat3* R = R_all.data() + size_t(t) * kNumJoints;
    R[j] = R[j] * T;
    for (int k = 0; k < kNumJoints; ++k)
      if (pl.anchor[size_t(k)] == j) R[k] = R[k] * T;
  }
}

// min_frames: bent frames a hinge rule needs (0.2 s of the clip)
std::array<double, kNumJoints> fix_twists(const Plan& pl, std::vector<Mat3>& R_all, int n,
                                          int min_frames) {
  std::array<double, kNumJoints> tau{};
  for (int j = 1; j < kNumJoints; ++j) {
    if (pl.src[size_t(j)] < 0 || is_branch(j)) continue;
    const HingeRule* rule = nullptr;
    for (const auto& h : kHinges)
      if (h.joint == j) rule = &h;
    // no twist degree of freedom of their own to speak of: spine segments, neck, collars, the
    // wrists (pronation happens in the forearm) and hands, also where they end the rig (Bandai's
    // wrists kept 53-82 deg of the rig's hand roll, a CMU-prediction hand a 174 deg flip)
    const bool spine_like = j == kSpine1 || j == kSpine2 || j == kNeck || j == kLCollar ||
                            j == kRCollar || j == kLWrist || j == kRWrist || j == kLHand ||
                            j == kRHand;
    // a hinge that the clip never bends enough says nothing about the twist: then, as for the
    // spine, zero mean twist relative to the parent (the rig's own axes are arbitrary: Bandai's
    // straight-legged clips kept 157-171 deg hip / ankle twists and 174 deg shoulder twists)
    bool fixed = false;
    if (rule) tau[size_t(j)] = hinge_twist(pl, *rule, R_all, n, min_frames, &fixed);
    // a neck that ends the rig (DeepMimic, Reallusion: head = neck) carries the head's turns
    const bool head_leaf = j == kNeck && pl.aim[size_t(j)] < 0;
    if ((spine_like && !head_leaf) || (rule && !fixed))
      tau[size_t(j)] = mean_zero_twist(pl, j, R_all, n);
    if (tau[size_t(j)] != 0.0) apply_twist(pl, j, tau[size_t(j)], R_all, n);
  }
  return tau;
}

// ---- standing is upright ------------------------------------------------------------------

// Standing, from source joint positions whatever the rig's axes: both knees straight within
// 15 deg and both thighs within 10 deg of the vertical seen from the side (the plane normal to the
// hip line), so a wide stance or an ASF rest with abducted legs counts.
bool standing_legs(const Vec3* p_src) {
  const Vec3 lateral = p_src[kLHip] - p_src[kRHip];
  if (lateral.norm() < 1e-9) return false;
  const Vec3 x = lateral.normalized();
  for (auto [h, k, a] :
       {std::array<int, 3>{kLHip, kLKnee, kLAnkle}, std::array<int, 3>{kRHip, kRKnee, kRAnkle}}) {
    const Vec3 thigh = p_src[k] - p_src[h], shank = p_src[a] - p_src[k];
    if (vector_angle(thigh, shank) > 15 * M_PI / 180) return false;
    const Vec3 side = thigh - thigh.dot(x) * x;  // the thigh seen from the side
    if (side.norm() < 1e-9 || vector_angle(side, -Vec3::UnitY()) > 10 * M_PI / 180) return false;
    if (vector_angle(thigh, -Vec3::UnitY()) > 35 * M_PI / 180) return false;
  }
  return true;
}

// signed forward pitch of a pelvis orientation: its up axis about its own lateral axis
double pelvis_pitch(const Mat3& R0) {
  const Vec3 x = R0.col(0), up = R0.col(1);
  const Vec3 v = Vec3::UnitY() - Vec3::UnitY().dot(x) * x;  // world up, in the sagittal plane
  return v.norm() < 1e-6 ? 0.0 : std::atan2(x.dot(v.cross(up)), v.dot(up));
}

// Rigs place the hip and first spine joints differently around the pelvis joint (Bandai's hips
// beside it, SMPL's below), so the best-fit pelvis of a person standing was pitched 15-25 deg
// forward with the hips flexed to match, in every family (issue 14: the networks learned that as
// standing and a still wearer came out crouched). The pelvis is turned about its lateral axis by
// the constant that makes it upright, on average, in the clip's standing frames (standing_legs,
// at least 0.25 s); without those, in the source's rest pose if that stands; else
// it is left alone. Returns the turn (rad).
double upright_pelvis(std::vector<Mat3>& R_all, const std::vector<Vec3>& p_src_all, int n,
                      double rest_pitch, int min_frames) {
  double sx = 0, sy = 0;
  int count = 0;
  for (int t = 0; t < n; ++t) {
    if (!standing_legs(p_src_all.data() + size_t(t) * kNumJoints)) continue;
    const double a = pelvis_pitch(R_all[size_t(t) * kNumJoints]);
    sx += std::cos(a);
    sy += std::sin(a);
    ++count;
  }
  double pitch = count >= min_frames ? std::atan2(sy, sx) : rest_pitch;
  if (!(std::abs(pitch) < 35 * M_PI / 180)) pitch = 0;  // implausible: leave the fit alone
  const Mat3 T = Eigen::AngleAxisd(-pitch, Vec3::UnitX()).toRotationMatrix();
  for (int t = 0; t < n; ++t) R_all[size_t(t) * kNumJoints] = R_all[size_t(t) * kNumJoints] * T;
  return -pitch;
}

// the pelvis pitch of the source's rest pose (or rest frame) when it stands, else 0
double rest_pelvis_pitch(const Plan& pl, const SourceMotion& src, const RetargetParams& params) {
  std::vector<Mat3> G;
  std::vector<Vec3> p;
  if (params.rest_frame >= 0) {
    source_fk(src, params.rest_frame, G, p);
  } else {
    source_rest_fk(src.skeleton, p);
    G.assign(size_t(src.skeleton.size()), Mat3::Identity());
  }
  Vec3 q[kNumJoints];
  for (int j = 0; j < kNumJoints; ++j)
    q[j] = pl.src[size_t(j)] >= 0 ? p[size_t(pl.src[size_t(j)])] : Vec3::Zero();
  if (!standing_legs(q)) return 0.0;
  Mat3 R[kNumJoints];
  solve_frame(pl, G, p, R);
  return pelvis_pitch(R[0]);
}

// Unmapped joints (Bandai's Spine2 and hands, ...) keep their parent's world rotation, so their
// local rotation is the identity. solve_frame set them before the twist fix turned their parents;
// copying again afterwards keeps that fix from reappearing as an opposite twist in the unmapped
// joint (a +-90 deg yaw pair on Spine2 / Spine3 and 175 deg on R_Hand in every Bandai clip).
void follow_parents(const Plan& pl, std::vector<Mat3>& R_all, int n) {
  for (int t = 0; t < n; ++t) {
    Mat3* R = R_all.data() + size_t(t) * kNumJoints;
    for (int j = 1; j < kNumJoints; ++j)  // parents come before children in the SMPL order
      if (pl.src[size_t(j)] < 0) R[j] = R[kParents[size_t(j)]];
  }
}

// the lowest level held for `hold` consecutive frames: min over t of max(v[t .. t+hold-1])
double lowest_held(const std::vector<double>& v, int hold) {
  if (v.empty()) return 0.0;
  hold = std::clamp(hold, 1, int(v.size()));
  double best = 1e300;
  for (size_t t = 0; t + size_t(hold) <= v.size(); ++t)
    best = std::min(best, *std::max_element(v.begin() + long(t), v.begin() + long(t) + hold));
  return best;
}

}  // namespace

// The whole retargeting of a clip as its passes (docs/retargeting.md): the plan, world rotations
// per frame (steps 1, 2, 4), the upright pelvis and twist fixes over the clip, local rotations and
// the leg-scaled root (step 5), the floor, the report; ~130 lines, each pass a few of them.
Motion retarget_motion(const SourceMotion& src, const JointMap& map, const BodyShape& target,
                       const RetargetParams& params, RetargetReport* report) {
  std::string err;
  if (!params.validate(&err)) throw Error("retarget: " + err);
  const int n = src.n_frames;
  const Plan pl = make_plan(src, map, target, params);

  // steps 1, 2, 4: world rotations per frame; remember source positions for the report
  std::vector<Mat3> R_all(size_t(n) * kNumJoints);
  std::vector<Vec3> p_src_all(size_t(n) * kNumJoints, Vec3::Zero());
  std::vector<Mat3> G;
  std::vector<Vec3> p;
  for (int t = 0; t < n; ++t) {
    source_fk(src, t, G, p);
    solve_frame(pl, G, p, R_all.data() + size_t(t) * kNumJoints);
    for (int j = 0; j < kNumJoints; ++j)
      if (pl.src[size_t(j)] >= 0)
        p_src_all[size_t(t) * kNumJoints + j] = p[size_t(pl.src[size_t(j)])];
  }
  double pelvis_turn = 0;
  if (params.upright_pelvis)
    pelvis_turn = upright_pelvis(R_all, p_src_all, n, rest_pelvis_pitch(pl, src, params),
                                 std::max(3, int(std::lround(0.25 * src.fps))));
  std::array<double, kNumJoints> tau{};
  if (params.fix_twist)
    tau = fix_twists(pl, R_all, n, std::max(3, int(std::lround(0.2 * src.fps))));
  follow_parents(pl, R_all, n);

  // local rotations and the root translation (step 5)
  Motion out;
  out.fps = src.fps;
  out.shape = target;
  out.resize(n);
  std::vector<Vec3> rest_src;
  source_rest_fk(src.skeleton, rest_src);
  auto src_len = [&](int a, int b) {
    return (rest_src[size_t(pl.src[size_t(a)])] - rest_src[size_t(pl.src[size_t(b)])]).norm();
  };
  const double leg_src = 0.5 * (src_len(kLHip, kLKnee) + src_len(kLKnee, kLAnkle) +
                                src_len(kRHip, kRKnee) + src_len(kRKnee, kRAnkle));
  const double leg_tgt = 0.5 * (target.offsets[kLKnee].norm() + target.offsets[kLAnkle].norm() +
                                target.offsets[kRKnee].norm() + target.offsets[kRAnkle].norm());
  const double scale = leg_src > 1e-6 ? leg_tgt / leg_src : 1.0;
  const Vec3 hip_mid_off = 0.5 * (target.offsets[kLHip] + target.offsets[kRHip]);
  std::vector<double> lowest(static_cast<size_t>(n));
  FkFrame fk;
  for (int t = 0; t < n; ++t) {
    const Mat3* R = R_all.data() + size_t(t) * kNumJoints;
    Mat3* L = out.frame(t);
    L[0] = R[0];
    for (int j = 1; j < kNumJoints; ++j) L[j] = R[kParents[size_t(j)]].transpose() * R[j];
    const Vec3* ps = p_src_all.data() + size_t(t) * kNumJoints;
    const Vec3 hip_mid = 0.5 * scale * (ps[kLHip] + ps[kRHip]);
    out.root_w[size_t(t)] = hip_mid - R[0] * hip_mid_off;
    forward_kinematics(target, L, out.root_w[size_t(t)], fk);
    double lo = 1e9;
    for (const Vec3& q : foot_points_w(target, fk)) lo = std::min(lo, q.y());
    lowest[size_t(t)] = lo;
  }
  const int hold = int(std::lround(params.floor_hold_s * src.fps));
  const double floor_y = params.fit_floor ? lowest_held(lowest, hold) : 0.0;
  for (auto& r : out.root_w) r.y() -= floor_y;

  if (report) {
    RetargetReport& rep = *report;
    rep = RetargetReport{};
    rep.family = map.family;
    rep.n_frames = n;
    rep.source_fps = src.fps;
    rep.scale = scale;
    rep.floor_offset = -floor_y;
    rep.pelvis_turn_deg = pelvis_turn * kRad2Deg;
    for (int j = 0; j < kNumJoints; ++j) rep.twist_fix_deg[size_t(j)] = tau[size_t(j)] * kRad2Deg;
    double lo = 1e9;
    int below = 0;
    for (int t = 0; t < n; ++t) {
      const double v = lowest[size_t(t)] - floor_y;
      if (v < lo) {
        lo = v;
        rep.lowest_foot_frame = t;
      }
      below += v < -0.01;
    }
    rep.lowest_foot_m = n ? lo : 0.0;
    rep.frames_below_1cm = n ? double(below) / n : 0.0;
    // bone direction fidelity: bone parent(j) -> j, both mapped
    double sum = 0, raw_sum = 0;
    long count = 0;
    for (int j = 1; j < kNumJoints; ++j) {
      const int pj = kParents[size_t(j)];
      rep.bone_mean_deg[size_t(j)] = rep.bone_max_deg[size_t(j)] = -1;
      if (pl.src[size_t(j)] < 0 || pl.src[size_t(pj)] < 0) continue;
      // the PSP direction of this bone in the parent's frame: the aim direction, or for the
      // branching joints the source direction averaged in the parent frame
      Vec3 u = Vec3::Zero();
      if (pl.aim[size_t(pj)] == j) {
        u = pl.d[size_t(pj)];
      } else {
        for (int t = 0; t < n; ++t) {
          const Vec3 v =
              p_src_all[size_t(t) * kNumJoints + j] - p_src_all[size_t(t) * kNumJoints + pj];
          if (v.norm() > 1e-6) u += R_all[size_t(t) * kNumJoints + pj].transpose() * v.normalized();
        }
        if (u.norm() < 1e-9) continue;
        u.normalize();
      }
      double bs = 0, bm = 0;
      long bc = 0;
      const Vec3 bone = target.offsets[size_t(j)];
      for (int t = 0; t < n; ++t) {
        const Vec3 v =
            p_src_all[size_t(t) * kNumJoints + j] - p_src_all[size_t(t) * kNumJoints + pj];
        if (v.norm() < 1e-6) continue;
        const Mat3& Rp = R_all[size_t(t) * kNumJoints + pj];
        const double e = vector_angle(v, Rp * u) * kRad2Deg;
        const double raw = vector_angle(v, Rp * bone) * kRad2Deg;
        bs += e;
        bm = std::max(bm, e);
        raw_sum += raw;
        rep.raw_max_bone_error_deg = std::max(rep.raw_max_bone_error_deg, raw);
        ++bc;
      }
      if (bc == 0) continue;
      rep.bone_mean_deg[size_t(j)] = bs / double(bc);
      rep.bone_max_deg[size_t(j)] = bm;
      rep.max_bone_error_deg = std::max(rep.max_bone_error_deg, bm);
      sum += bs;
      count += bc;
    }
    rep.mean_bone_error_deg = count ? sum / double(count) : 0.0;
    rep.raw_mean_bone_error_deg = count ? raw_sum / double(count) : 0.0;
  }
  return out;
}

}  // namespace psp::retarget
