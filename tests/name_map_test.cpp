#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "retarget/name_maps.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

SourceSkeleton chain(const std::vector<std::string>& names) {
  SourceSkeleton s;
  for (size_t i = 0; i < names.size(); ++i) {
    s.names.push_back(names[i]);
    s.parents.push_back(i == 0 ? -1 : 0);
    s.offsets.push_back(Vec3(0, 0.1, 0));
    s.end_sites.push_back(Vec3::Zero());
  }
  return s;
}

const std::vector<std::string> kCore = {
    "Hips",         "LeftUpLeg", "RightUpLeg", "LeftLeg",      "RightLeg",     "LeftFoot",
    "RightFoot",    "Neck",      "Head",       "LeftArm",      "RightArm",     "LeftForeArm",
    "RightForeArm", "LeftHand",  "RightHand",  "LeftShoulder", "RightShoulder"};

TEST(NameMaps, DetectsEachFamily) {
  auto with = [](std::vector<std::string> v, std::initializer_list<const char*> more) {
    for (auto m : more) v.push_back(m);
    return v;
  };
  EXPECT_EQ(detect_joint_map(chain(with(kCore, {"LowerBack", "Spine", "Spine1"}))).family,
            "cmu-bvh");
  EXPECT_EQ(detect_joint_map(chain(with(kCore, {"Spine", "Spine1", "Spine2"}))).family,
            "mixamo/noitom");
  EXPECT_EQ(detect_joint_map(chain(with(kCore, {"Spine", "Spine1", "Spine2", "Spine3"}))).family,
            "mixamo/noitom");
  const JointMap bandai = detect_joint_map(
      chain({"joint_Root", "Hips",       "Spine",      "Chest",      "Neck",       "Head",
             "Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L",     "Shoulder_R", "UpperArm_R",
             "LowerArm_R", "Hand_R",     "UpperLeg_L", "LowerLeg_L", "Foot_L",     "Toes_L",
             "UpperLeg_R", "LowerLeg_R", "Foot_R",     "Toes_R"}));
  EXPECT_EQ(bandai.family, "bandai");
  EXPECT_EQ(bandai.source[body::kSpine2], -1);
  EXPECT_EQ(bandai.source[body::kPelvis], 1);
  EXPECT_EQ(detect_joint_map(
                chain({"root",    "lfemur",    "rfemur",    "ltibia",   "rtibia",    "lfoot",
                       "rfoot",   "lowerback", "upperback", "thorax",   "lowerneck", "upperneck",
                       "head",    "lclavicle", "rclavicle", "lhumerus", "rhumerus",  "lradius",
                       "rradius", "lwrist",    "rwrist"}))
                .family,
            "cmu-asf");
  EXPECT_EQ(
      detect_joint_map(chain({"pelvis",     "thigh_l",    "thigh_r",    "calf_l",     "calf_r",
                              "foot_l",     "foot_r",     "spine_01",   "spine_02",   "spine_03",
                              "neck_01",    "head",       "clavicle_l", "clavicle_r", "upperarm_l",
                              "upperarm_r", "lowerarm_l", "lowerarm_r", "hand_l",     "hand_r"}))
          .family,
      "unreal");
  EXPECT_EQ(detect_joint_map(chain({"hip", "abdomen", "chest", "neck", "head", "lCollar", "rCollar",
                                    "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand",
                                    "lThigh", "rThigh", "lShin", "rShin", "lFoot", "rFoot"}))
                .family,
            "daz");
  EXPECT_EQ(
      detect_joint_map(chain({"CC_Base_Hip",        "CC_Base_Pelvis",     "CC_Base_L_Thigh",
                              "CC_Base_R_Thigh",    "CC_Base_L_Calf",     "CC_Base_R_Calf",
                              "CC_Base_L_Foot",     "CC_Base_R_Foot",     "CC_Base_Waist",
                              "CC_Base_Spine01",    "CC_Base_Spine02",    "CC_Base_NeckTwist01",
                              "CC_Base_Head",       "CC_Base_L_Clavicle", "CC_Base_R_Clavicle",
                              "CC_Base_L_Upperarm", "CC_Base_R_Upperarm", "CC_Base_L_Forearm",
                              "CC_Base_R_Forearm",  "CC_Base_L_Hand",     "CC_Base_R_Hand"}))
          .family,
      "iclone");
}

// found by fuzzing (issue 16): a number beyond double's range made nlohmann throw out_of_range,
// which nobody caught: psp terminated instead of naming the file
TEST(NameMaps, AJointMapWithAnOverflowingNumberIsAnErrorNotACrash) {
  const std::string path = ::testing::TempDir() + "/overflow_map.json";
  std::ofstream(path) << "{\"Pelvis\": -2.19e34537958967}";
  SourceSkeleton skel;
  skel.names = {"Pelvis"};
  skel.parents = {-1};
  skel.offsets = {Vec3::Zero()};
  skel.end_sites = {Vec3::Zero()};
  try {
    read_joint_map(path, skel);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overflow_map.json: invalid JSON"), std::string::npos)
        << e.what();
  }
}

TEST(NameMaps, NamespacesAndCaseAreIgnored) {
  std::vector<std::string> v;
  for (const auto& n : kCore) v.push_back("mixamorig:" + n);
  v.push_back("mixamorig:Spine");
  v.push_back("MIXAMORIG:SPINE2");
  const JointMap m = detect_joint_map(chain(v));
  EXPECT_EQ(m.family, "mixamo/noitom");
  EXPECT_EQ(m.source[body::kSpine3], int(v.size()) - 1);
}

TEST(NameMaps, UnknownSkeletonListsUnmappedJoints) {
  try {
    detect_joint_map(chain({"a", "b", "c"}), "weird.bvh");
    FAIL();
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("weird.bvh"), std::string::npos);
    EXPECT_NE(w.find("L_Knee"), std::string::npos);
    EXPECT_NE(w.find("--map"), std::string::npos);
  }
}

TEST(NameMaps, UserJsonMap) {
  const SourceSkeleton s = chain({"p", "lt", "rt", "lk", "rk", "la", "ra", "chest", "nk", "hd",
                                  "ls", "rs", "le", "re", "lw", "rw"});
  const std::string path = ::testing::TempDir() + "/map.json";
  std::ofstream(path)
      << R"({"Pelvis": "p", "L_Hip": "lt", "R_Hip": "rt", "L_Knee": "lk", "R_Knee": "rk",
    "L_Ankle": "la", "R_Ankle": "ra", "Spine3": "chest", "Neck": "nk", "Head": "hd",
    "L_Shoulder": "ls", "R_Shoulder": "rs", "L_Elbow": "le", "R_Elbow": "re", "L_Wrist": "lw",
    "R_Wrist": "rw", "Spine1": ""})";
  const JointMap m = read_joint_map(path, s);
  EXPECT_EQ(m.family, "user");
  EXPECT_EQ(m.source[body::kLElbow], 12);
  EXPECT_EQ(m.source[body::kSpine1], -1);
  std::ofstream(path) << R"({"Pelvis": "p", "Elbow": "le"})";
  EXPECT_THROW(read_joint_map(path, s), Error);
  std::ofstream(path) << R"({"Pelvis": "p"})";
  try {
    read_joint_map(path, s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("L_Hip"), std::string::npos);
  }
  std::ofstream(path) << "{ not json";
  EXPECT_THROW(read_joint_map(path, s), Error);
  // every joint on one source joint (issue 16: zero-length bones, a "perfect" 0.000 deg fidelity)
  {
    std::ofstream out(path);
    out << "{";
    for (int j = 0; j < body::kNumJoints; ++j)
      out << (j ? ", " : "") << '"' << body::kJointNames[size_t(j)] << "\": \"p\"";
    out << "}";
  }
  try {
    read_joint_map(path, s);
    FAIL() << "accepted a map onto one joint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a limb joint needs a source joint of its own"),
              std::string::npos)
        << e.what();
  }
  // the trunk may share (one chest joint for Spine1 and Spine3, head = neck: DeepMimic, Reallusion)
  std::ofstream(path)
      << R"({"Pelvis": "p", "L_Hip": "lt", "R_Hip": "rt", "L_Knee": "lk", "R_Knee": "rk",
    "L_Ankle": "la", "R_Ankle": "ra", "Spine1": "chest", "Spine3": "chest", "Neck": "nk", "Head": "nk",
    "L_Shoulder": "ls", "R_Shoulder": "rs", "L_Elbow": "le", "R_Elbow": "re", "L_Wrist": "lw", "R_Wrist": "rw"})";
  EXPECT_EQ(read_joint_map(path, s).source[body::kSpine1],
            read_joint_map(path, s).source[body::kSpine3]);
}

}  // namespace
}  // namespace psp::io
