#include "retarget/name_maps.h"

#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::retarget {

using namespace io;  // the source skeletons and file readers

namespace {

// One family: per PSP joint, alternatives separated by '|'; a leading '?' marks an optional
// joint (not counted against the family when absent); "" = not driven by this family.
struct Family {
  const char* name;
  std::array<const char*, body::kNumJoints> names;
};

// order: Pelvis L_Hip R_Hip Spine1 L_Knee R_Knee Spine2 L_Ankle R_Ankle Spine3 L_Foot R_Foot
//        Neck L_Collar R_Collar Head L_Shoulder R_Shoulder L_Elbow R_Elbow L_Wrist R_Wrist
//        L_Hand R_Hand
const Family kFamilies[] = {
    {"psp", {"Pelvis",  "L_Hip",    "R_Hip",    "Spine1",  "L_Knee",     "R_Knee",
             "Spine2",  "L_Ankle",  "R_Ankle",  "Spine3",  "L_Foot",     "R_Foot",
             "Neck",    "L_Collar", "R_Collar", "Head",    "L_Shoulder", "R_Shoulder",
             "L_Elbow", "R_Elbow",  "L_Wrist",  "R_Wrist", "L_Hand",     "R_Hand"}},
    // Bandai Namco Research Motion: no second spine joint, no hand end joints
    {"bandai", {"Hips",       "UpperLeg_L", "UpperLeg_R", "Spine",  "LowerLeg_L", "LowerLeg_R",
                "",           "Foot_L",     "Foot_R",     "Chest",  "?Toes_L",    "?Toes_R",
                "Neck",       "Shoulder_L", "Shoulder_R", "Head",   "UpperArm_L", "UpperArm_R",
                "LowerArm_L", "LowerArm_R", "Hand_L",     "Hand_R", "",           ""}},
    // CMU BVH as converted by MotionBuilder (cgspeed): LowerBack-Spine-Spine1, Spine1 branches
    {"cmu-bvh",
     {"Hips",
      "LeftUpLeg",
      "RightUpLeg",
      "LowerBack",
      "LeftLeg",
      "RightLeg",
      "Spine",
      "LeftFoot",
      "RightFoot",
      "Spine1",
      "?LeftToeBase",
      "?RightToeBase",
      "Neck",
      "LeftShoulder",
      "RightShoulder",
      "Head",
      "LeftArm",
      "RightArm",
      "LeftForeArm",
      "RightForeArm",
      "LeftHand",
      "RightHand",
      "?LeftFingerBase|LeftHandIndex1",
      "?RightFingerBase|RightHandIndex1"}},
    // Mixamo (mixamorig:) and Noitom Axis: Spine-Spine1-Spine2(-Spine3), the last one branches
    {"mixamo/noitom",
     {"Hips",
      "LeftUpLeg",
      "RightUpLeg",
      "Spine",
      "LeftLeg",
      "RightLeg",
      "?Spine1",
      "LeftFoot",
      "RightFoot",
      "Spine3|Spine2",
      "?LeftToeBase|LeftToe_End",
      "?RightToeBase|RightToe_End",
      "Neck",
      "LeftShoulder",
      "RightShoulder",
      "Head",
      "LeftArm",
      "RightArm",
      "LeftForeArm",
      "RightForeArm",
      "LeftHand",
      "RightHand",
      "?LeftHandMiddle1|LeftInHandMiddle",
      "?RightHandMiddle1|RightInHandMiddle"}},
    // CMU / HDM05 ASF: each joint sits at the start of the bone it is named after
    {"cmu-asf", {"root",      "lfemur",    "rfemur",    "lowerback", "ltibia",   "rtibia",
                 "upperback", "lfoot",     "rfoot",     "thorax",    "?ltoes",   "?rtoes",
                 "lowerneck", "lclavicle", "rclavicle", "head",      "lhumerus", "rhumerus",
                 "lradius",   "rradius",   "lwrist",    "rwrist",    "?lhand",   "?rhand"}},
    // Reallusion iClone / Character Creator (CC_Base_)
    {"iclone",
     {"CC_Base_Pelvis|CC_Base_Hip",
      "CC_Base_L_Thigh",
      "CC_Base_R_Thigh",
      "CC_Base_Waist",
      "CC_Base_L_Calf",
      "CC_Base_R_Calf",
      "?CC_Base_Spine01",
      "CC_Base_L_Foot",
      "CC_Base_R_Foot",
      "CC_Base_Spine02",
      "?CC_Base_L_ToeBase",
      "?CC_Base_R_ToeBase",
      "CC_Base_NeckTwist01",
      "CC_Base_L_Clavicle",
      "CC_Base_R_Clavicle",
      "CC_Base_Head",
      "CC_Base_L_Upperarm",
      "CC_Base_R_Upperarm",
      "CC_Base_L_Forearm",
      "CC_Base_R_Forearm",
      "CC_Base_L_Hand",
      "CC_Base_R_Hand",
      "?CC_Base_L_Mid1",
      "?CC_Base_R_Mid1"}},
    // Daz Genesis / Poser: hip-abdomen-chest (Genesis 3+: abdomenLower..chestUpper, *Bend bones)
    {"daz",
     {"hip",
      "lThigh|lThighBend",
      "rThigh|rThighBend",
      "abdomen|abdomenLower",
      "lShin",
      "rShin",
      "?abdomen2|abdomenUpper",
      "lFoot",
      "rFoot",
      "chest|chestUpper",
      "?lToe",
      "?rToe",
      "neck|neckLower",
      "lCollar",
      "rCollar",
      "head",
      "lShldr|lShldrBend",
      "rShldr|rShldrBend",
      "lForeArm|lForearmBend",
      "rForeArm|rForearmBend",
      "lHand",
      "rHand",
      "?lMid1|lCarpal2",
      "?rMid1|rCarpal2"}},
    // Unreal Engine mannequin (UE4 spine_01..03, UE5 spine_01..05) and MPFB2's game_engine rig
    {"unreal",
     {"pelvis",
      "thigh_l",
      "thigh_r",
      "spine_01",
      "calf_l",
      "calf_r",
      "?spine_02",
      "foot_l",
      "foot_r",
      "spine_05|spine_03",
      "?ball_l",
      "?ball_r",
      "neck_01",
      "clavicle_l",
      "clavicle_r",
      "head",
      "upperarm_l",
      "upperarm_r",
      "lowerarm_l",
      "lowerarm_r",
      "hand_l",
      "hand_r",
      "?middle_01_l|middle_metacarpal_l",
      "?middle_01_r|middle_metacarpal_r"}},
};

// drops a "namespace:" or "a|b|" path prefix and lower-cases
std::string normalize(const std::string& name) {
  const size_t cut = name.find_last_of(":|");
  return to_lower(cut == std::string::npos ? name : name.substr(cut + 1));
}

int find_normalized(const SourceSkeleton& skel, const std::string& want) {
  const std::string w = normalize(want);
  for (int i = 0; i < skel.size(); ++i)
    if (normalize(skel.names[size_t(i)]) == w) return i;
  return -1;
}

struct Resolved {
  JointMap map;
  int found = 0, wanted = 0;
};

Resolved resolve(const SourceSkeleton& skel, const Family& fam) {
  Resolved r;
  r.map.family = fam.name;
  for (int j = 0; j < body::kNumJoints; ++j) {
    std::string spec = fam.names[size_t(j)];
    r.map.source[size_t(j)] = -1;
    if (spec.empty()) continue;
    const bool optional = spec[0] == '?';
    if (optional) spec = spec.substr(1);
    size_t start = 0;
    while (start <= spec.size()) {
      size_t bar = spec.find('|', start);
      if (bar == std::string::npos) bar = spec.size();
      const int idx = find_normalized(skel, spec.substr(start, bar - start));
      if (idx >= 0) {
        r.map.source[size_t(j)] = idx;
        break;
      }
      start = bar + 1;
    }
    if (!optional) ++r.wanted;
    if (!optional && r.map.source[size_t(j)] >= 0) ++r.found;
  }
  return r;
}

std::string missing_required(const JointMap& m) {
  std::string s;
  for (int j = 0; j < body::kNumJoints; ++j)
    if (joint_required(j) && m.source[size_t(j)] < 0)
      s += (s.empty() ? "" : ", ") + std::string(body::kJointNames[size_t(j)]);
  return s;
}

}  // namespace

bool joint_required(int j) {
  using namespace body;
  switch (j) {
    case kSpine1:
    case kSpine2:
    case kLFoot:
    case kRFoot:
    case kLCollar:
    case kRCollar:
    case kLHand:
    case kRHand:
      return false;
    default:
      return true;
  }
}

std::vector<std::string> builtin_families() {
  std::vector<std::string> v;
  for (const auto& f : kFamilies) v.emplace_back(f.name);
  return v;
}

JointMap detect_joint_map(const SourceSkeleton& skel, const std::string& file) {
  const Resolved* best = nullptr;
  std::vector<Resolved> all;
  for (const auto& f : kFamilies) all.push_back(resolve(skel, f));
  for (const auto& r : all) {
    if (!best || r.found * best->wanted > best->found * r.wanted ||
        (r.found * best->wanted == best->found * r.wanted && r.found > best->found))
      best = &r;
  }
  const std::string miss = missing_required(best->map);
  if (!miss.empty()) {
    std::string names;
    for (int i = 0; i < skel.size() && i < 60; ++i) names += (i ? " " : "") + skel.names[size_t(i)];
    throw Error((file.empty() ? std::string("skeleton") : file) +
                ": unknown skeleton; closest built-in family '" + best->map.family +
                "' leaves these PSP joints unmapped: " + miss +
                ". Give a JSON joint map (--map FILE). Source joints: " + names);
  }
  return best->map;
}

JointMap builtin_joint_map(const SourceSkeleton& skel, const std::string& family,
                           const std::string& file) {
  for (const auto& f : kFamilies) {
    if (family != f.name) continue;
    Resolved r = resolve(skel, f);
    const std::string miss = missing_required(r.map);
    if (!miss.empty()) throw Error(file + ": family '" + family + "' leaves unmapped: " + miss);
    return r.map;
  }
  throw Error("unknown skeleton family '" + family + "'");
}

std::array<std::string, body::kNumJoints> family_joint_names(const std::string& family) {
  for (const auto& f : kFamilies) {
    if (family != f.name) continue;
    std::array<std::string, body::kNumJoints> out;
    for (int j = 0; j < body::kNumJoints; ++j) {
      std::string spec = f.names[size_t(j)];
      if (!spec.empty() && spec[0] == '?') spec = spec.substr(1);
      out[size_t(j)] = spec.substr(0, spec.find('|'));
    }
    return out;
  }
  throw Error("unknown skeleton family '" + family + "'");
}

JointMap read_joint_map(const std::string& path, const SourceSkeleton& skel) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open joint map");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {  // parse errors, and a number overflow (fuzzing)
    throw Error(path + ": invalid JSON: " + e.what());
  }
  if (!j.is_object()) throw Error(path + ": expected an object {\"Pelvis\": \"source name\", ...}");
  JointMap m;
  m.family = "user";
  m.source.fill(-1);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int t = body::joint_index(it.key());
    if (t < 0)
      throw Error(path + ": key '" + it.key() + "': not a PSP joint name (Pelvis, L_Hip, ...)");
    if (!it.value().is_string()) throw Error(path + ": key '" + it.key() + "': expected a string");
    const std::string name = it.value().get<std::string>();
    if (name.empty()) continue;
    const int s = skel.find(name) >= 0 ? skel.find(name) : find_normalized(skel, name);
    if (s < 0)
      throw Error(path + ": key '" + it.key() + "': source joint '" + name +
                  "' not in the skeleton");
    m.source[size_t(t)] = s;
  }
  const std::string miss = missing_required(m);
  if (!miss.empty()) throw Error(path + ": these required PSP joints are unmapped: " + miss);
  // a limb joint needs a source joint of its own: a map sending everything to one joint made every
  // bone zero-length and reported a perfect 0.000 deg fidelity (issue 16). The trunk may share
  // (DeepMimic and Reallusion have one chest joint for Spine1 / Spine3 and head = neck).
  using namespace body;
  for (int j : {kLHip, kRHip, kLKnee, kRKnee, kLAnkle, kRAnkle, kLShoulder, kRShoulder, kLElbow,
                kRElbow, kLWrist, kRWrist})
    for (int k = 0; k < kNumJoints; ++k)
      if (k != j && m.source[size_t(k)] >= 0 && m.source[size_t(k)] == m.source[size_t(j)])
        throw Error(path + ": key '" + kJointNames[size_t(j)] + "': source joint '" +
                    skel.names[size_t(m.source[size_t(j)])] + "' also drives " +
                    kJointNames[size_t(k)] + "; a limb joint needs a source joint of its own");
  return m;
}

}  // namespace psp::retarget
