// Acceptance on the shared motion capture (skipped with a message when ../shared/data is absent):
// every file of Bandai dataset 1, HDM05 and CMU subject 5 loads; retargeting fidelity.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "body/kinematics.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "retarget/motion_file.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

namespace fs = std::filesystem;

std::string data_or_skip() {
  try {
    return resolve_data_dir();
  } catch (const Error& e) {
    return "";
  }
}

struct Totals {
  int files = 0, within_2cm = 0;
  double err_sum = 0, err_max = 0, worst_lowest = 0;
  long frames = 0;
  std::string worst_file;
};

Totals convert_all(const std::string& dir, const std::string& filter, bool tpose_first) {
  Totals t;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string p = e.path().string(), ext = e.path().extension().string();
    if ((ext != ".bvh" && ext != ".amc") || p.find(filter) == std::string::npos) continue;
    MotionLoadParams lp;
    if (tpose_first) use_tpose_first_frame(lp);
    RetargetReport rep;
    const body::Motion m = load_motion(p, lp, &rep);  // throws on failure: the test fails
    ++t.files;
    t.frames += m.n_frames();
    t.err_sum += rep.mean_bone_error_deg * m.n_frames();
    t.err_max = std::max(t.err_max, rep.max_bone_error_deg);
    t.within_2cm += std::abs(rep.lowest_foot_m) <= 0.02;
    if (std::abs(rep.lowest_foot_m) > std::abs(t.worst_lowest)) {
      t.worst_lowest = rep.lowest_foot_m;
      t.worst_file = p;
    }
  }
  return t;
}

class SharedMocap
    : public ::testing::TestWithParam<std::tuple<const char*, const char*, bool, int>> {};

TEST_P(SharedMocap, LoadsAndRetargetsFaithfully) {
  const std::string data = data_or_skip();
  if (data.empty())
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  const auto [archive, filter, tpose_first, expected_files] = GetParam();
  const std::string dir = unpack_archive(data + "/mocap/" + archive);
  const Totals t = convert_all(dir, filter, tpose_first);
  EXPECT_EQ(t.files, expected_files);
  const double mean = t.err_sum / double(t.frames);
  EXPECT_LE(mean, 3.0);
  std::printf(
      "[ data ] %s%s: %d files, %.1f min at 60 Hz, bone direction mean %.3f max %.2f deg, "
      "%d/%d clips with the lowest foot within 2 cm (worst %.1f cm: %s)\n",
      archive, filter, t.files, t.frames / 3600.0, mean, t.err_max, t.within_2cm, t.files,
      100 * t.worst_lowest, fs::path(t.worst_file).filename().c_str());
  EXPECT_GE(t.within_2cm, t.files - 1);
}

INSTANTIATE_TEST_SUITE_P(Datasets, SharedMocap,
                         ::testing::Values(std::make_tuple("bandai-namco-1.tar.xz", "", false, 174),
                                           std::make_tuple("hdm05-cuts.tar.xz", "", false, 288),
                                           std::make_tuple("cmu-iclone-subjects-01-07.tar.xz",
                                                           "/005/", true, 20)));

// ---- label plausibility per skeleton family (issue 14: a Bandai twist pair poisoned every label)

// the bone a joint's twist is about: towards its first child, or its own bone for a leaf
Vec3 twist_axis(int j) {
  const body::BodyShape& b = body::template_body();
  for (int k = 1; k < body::kNumJoints; ++k)
    if (body::kParents[size_t(k)] == j && body::mirror_joint(k) == k)
      return b.offsets[size_t(k)].normalized();
  for (int k = 1; k < body::kNumJoints; ++k)
    if (body::kParents[size_t(k)] == j) return b.offsets[size_t(k)].normalized();
  return b.offsets[size_t(j)].normalized();
}

// A clip may hold a rotation for its whole length: a squat with the knees out (hips), a guiding
// gesture palm up (forearm supination: elbows), looking over the shoulder while walking backwards
// (neck, head), a stance with the feet turned out (ankles), HDM05's elbow-to-knee exercise turning
// the chest for its whole repetition (Spine3 45). Arms overhead leave the shoulder's
// swing-twist split undefined (Codman's paradox), so a shoulder is checked over the set only.
// Elsewhere a clip's mean twist beyond 30 deg is a label error.
double clip_limit_deg(int j) {
  switch (j) {
    case body::kLShoulder:
    case body::kRShoulder:
      return 181;
    case body::kLHip:
    case body::kRHip:
    case body::kNeck:
    case body::kHead:
    case body::kLElbow:
    case body::kRElbow:
      return 120;
    case body::kLAnkle:
    case body::kRAnkle:
    case body::kSpine3:
      return 60;
    default:
      return 30;
  }
}

// Over a whole set a convention error shows in every clip (Bandai's Spine2 was at 90 deg): the
// set's mean twist stays within 10 deg, but where whole sets lean one way for real: knees out in
// HDM05's squats and jumps (hips 11), arms hanging with the elbows a little bent and the forearms
// in front (DeepMimic shoulders 22-23, iClone 21), the side-on stance of sword-and-shield fighting
// with the head turned to the opponent (Reallusion neck 34).
double set_limit_deg(int j) {
  switch (j) {
    case body::kLHip:
    case body::kRHip:
      return 20;
    case body::kLShoulder:
    case body::kRShoulder:
      return 30;
    case body::kNeck:
    case body::kHead:
      return 40;
    default:
      return 10;
  }
}

struct TwistAudit {
  std::array<double, body::kNumJoints> sx{}, sy{};  // the whole set's twists (circular mean)
  double family_mean(int j) const {
    return std::abs(std::atan2(sy[size_t(j)], sx[size_t(j)])) * 180 / M_PI;
  }
  int clips = 0;
  std::array<double, body::kNumJoints> worst{};  // largest |mean twist| of a clip, deg
  std::array<std::string, body::kNumJoints> worst_clip;
};

// circular mean of each joint's local twist over a clip
void audit_clip(const body::Motion& m, const std::string& name, TwistAudit& a) {
  ++a.clips;
  for (int j = 1; j < body::kNumJoints; ++j) {
    const Vec3 d = twist_axis(j);
    double sx = 0, sy = 0;
    for (int t = 0; t < m.n_frames(); ++t) {
      const double tw = twist_angle(m.frame(t)[j], d);
      sx += std::cos(tw);
      sy += std::sin(tw);
      a.sx[size_t(j)] += std::cos(tw);
      a.sy[size_t(j)] += std::sin(tw);
    }
    const double deg = std::abs(std::atan2(sy, sx)) * 180 / M_PI;
    if (deg > a.worst[size_t(j)]) {
      a.worst[size_t(j)] = deg;
      a.worst_clip[size_t(j)] = name;
    }
  }
}

// Standing frames, found from joint positions alone (they do not depend on the label
// conventions under test): knees straight within 15 deg, thighs within 10 deg of the vertical
// seen from the side (the retargeter's own rule, restated here on the output).
bool standing(const body::FkFrame& f) {
  const Vec3 x = Vec3(f.p_wj[body::kLHip] - f.p_wj[body::kRHip]).normalized();
  for (auto [h, k, a] : {std::tuple{body::kLHip, body::kLKnee, body::kLAnkle},
                         std::tuple{body::kRHip, body::kRKnee, body::kRAnkle}}) {
    const Vec3 thigh = f.p_wj[size_t(k)] - f.p_wj[size_t(h)],
               shank = f.p_wj[size_t(a)] - f.p_wj[size_t(k)];
    const Vec3 side = thigh - thigh.dot(x) * x;
    if (vector_angle(thigh, shank) > 15 * M_PI / 180 ||
        vector_angle(side, -Vec3::UnitY()) > 10 * M_PI / 180 ||
        vector_angle(thigh, -Vec3::UnitY()) > 35 * M_PI / 180)
      return false;
  }
  return true;
}

// sagittal angle of bone direction v (in the parent frame) from straight down, positive forward
double flexion(const Vec3& v) { return std::atan2(v.z(), -v.y()); }

struct StandingStats {
  long frames = 0;
  double pitch = 0, hip_flex = 0, knee_flex = 0, spine_twist = 0;  // sums, deg
};

void add_standing(const body::Motion& m, StandingStats& st) {
  const auto fk = body::forward_kinematics(m);
  const double deg = 180 / M_PI;
  const body::BodyShape& b = m.shape;
  for (int t = 0; t < m.n_frames(); ++t) {
    if (!standing(fk[size_t(t)])) continue;
    const Mat3* R = m.frame(t);
    ++st.frames;
    const Vec3 up = R[0].col(1);
    st.pitch += std::atan2(up.z(), up.y()) * deg;  // forward lean of the pelvis
    double hf = 0, kf = 0;
    for (auto [h, k] :
         {std::pair{body::kLHip, body::kLKnee}, std::pair{body::kRHip, body::kRKnee}}) {
      hf += 0.5 * flexion(R[h] * b.offsets[size_t(k)]) - 0.5 * flexion(b.offsets[size_t(k)]);
      const int a = k == body::kLKnee ? body::kLAnkle : body::kRAnkle;
      kf += -0.5 * (flexion(R[k] * b.offsets[size_t(a)]) - flexion(b.offsets[size_t(a)]));
    }
    st.hip_flex += hf * deg;
    st.knee_flex += kf * deg;
    double tw = 0;
    for (int j : {body::kSpine1, body::kSpine2, body::kSpine3, body::kNeck})
      tw = std::max(tw, std::abs(twist_angle(R[j], twist_axis(j))));
    st.spine_twist += tw * deg;
  }
}

class FamilyLabels : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

// Over the whole set no joint's mean twist beyond set_limit_deg, per clip within clip_limit_deg.
// Standing frames are an upright,
// untwisted SMPL pose: on average the pelvis within 5 deg of upright (sagittal) and hip flexion
// within 8 deg (the thighs are vertical by selection, so a flexed hip is a pelvis convention
// error; knee flexion is geometry and only reported), the largest spine / neck twist within 8 deg.
TEST_P(FamilyLabels, MeanTwistsArePlausibleAndStandingIsUpright) {
  const std::string data = data_or_skip();
  if (data.empty())
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  const auto [archive, filter] = GetParam();
  const std::string dir = unpack_archive(data + "/mocap/" + archive);
  TwistAudit a;
  StandingStats st;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string p = e.path().string(), ext = e.path().extension().string();
    if ((ext != ".bvh" && ext != ".amc") || p.find(filter) == std::string::npos) continue;
    MotionLoadParams lp;
    if (p.find("cmu-iclone") != std::string::npos) use_tpose_first_frame(lp);
    const body::Motion m = load_motion(p, lp);
    audit_clip(m, e.path().filename().string(), a);
    add_standing(m, st);
  }
  ASSERT_GT(a.clips, 0);
  std::string line;
  for (int j = 1; j < body::kNumJoints; ++j) {
    line += fmt::format(" {} {:.0f}/{:.0f}", body::kJointNames[size_t(j)], a.family_mean(j),
                        a.worst[size_t(j)]);
    EXPECT_LT(a.family_mean(j), set_limit_deg(j))
        << archive << ": " << body::kJointNames[size_t(j)] << " (systematic)";
    EXPECT_LT(a.worst[size_t(j)], clip_limit_deg(j))
        << archive << ": " << body::kJointNames[size_t(j)] << " in " << a.worst_clip[size_t(j)];
  }
  std::printf(
      "[ data ] %s%s: %d clips, mean twist per joint, over the set / largest of a clip (deg):%s\n",
      archive, filter, a.clips, line.c_str());
  if (st.frames < 30) {  // HDM05 cuts, CMU playground / dance and Reallusion hardly stand still
    std::printf(
        "[ data ] %s: %ld standing frames, too few to check (the pelvis is set upright from the "
        "rig's rest pose there)\n",
        archive, st.frames);
    return;
  }
  const double n = double(st.frames);
  std::printf(
      "[ data ] %s standing: %ld frames, pelvis pitch %.1f deg, hip flexion %.1f, knee flexion "
      "%.1f, "
      "largest spine/neck twist %.1f\n",
      archive, st.frames, st.pitch / n, st.hip_flex / n, st.knee_flex / n, st.spine_twist / n);
  EXPECT_LT(std::abs(st.pitch / n), 5.0);
  EXPECT_LT(std::abs(st.hip_flex / n), 8.0);
  EXPECT_LT(st.spine_twist / n, 8.0);
}

INSTANTIATE_TEST_SUITE_P(Families, FamilyLabels,
                         ::testing::Values(std::make_tuple("bandai-namco-1.tar.xz", ""),
                                           std::make_tuple("bandai-namco-2.tar.xz", "_normal_00"),
                                           std::make_tuple("hdm05-cuts.tar.xz", ""),
                                           std::make_tuple("cmu-iclone-subjects-01-07.tar.xz", ""),
                                           std::make_tuple("cmu-prediction.tar.xz", ""),
                                           std::make_tuple("deepmimic-skills.tar.xz", ""),
                                           std::make_tuple("ase-reallusion-sword-shield.tar.xz",
                                                           "")),
                         [](const auto& info) {
                           std::string n = std::get<0>(info.param);
                           n = n.substr(0, n.find('.'));
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
}  // namespace psp::io
