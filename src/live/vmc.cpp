#include "live/vmc.h"

namespace psp::live {

const std::array<const char*, kVmcBones> kVmcBoneNames = {
    "Hips",         "LeftUpperLeg",  "RightUpperLeg", "Spine",      "LeftLowerLeg", "RightLowerLeg",
    "Chest",        "LeftFoot",      "RightFoot",     "UpperChest", "LeftToes",     "RightToes",
    "Neck",         "LeftShoulder",  "RightShoulder", "Head",       "LeftUpperArm", "RightUpperArm",
    "LeftLowerArm", "RightLowerArm", "LeftHand",      "RightHand"};

Vec3 unity_from_model(const Vec3& p) { return Vec3(-p.x(), p.y(), p.z()); }
Quat unity_from_model(const Quat& q) { return Quat(q.w(), q.x(), -q.y(), -q.z()); }

namespace {
void transform(OscWriter& w, const Vec3& p, const Quat& q) {
  for (int k = 0; k < 3; ++k) w.add_float(float(p[k]));
  w.add_float(float(q.x())), w.add_float(float(q.y())), w.add_float(float(q.z())),
      w.add_float(float(q.w()));
}
}  // namespace

void encode_vmc(const body::BodyShape& shape, const VmcFrame& f, int part, OscWriter& w) {
  w.begin_bundle();
  const int first = part == 0 ? 0 : kVmcBonesInFirst,
            last = part == 0 ? kVmcBonesInFirst : kVmcBones;
  if (part == 0) {
    w.begin_message("/VMC/Ext/OK",
                    "iiii");  // loaded, calibration state 3 = calibrated, mode 0, tracking status
    w.add_int(1), w.add_int(3), w.add_int(0), w.add_int(f.tracking ? 1 : 0);
    w.end_message();
    w.begin_message("/VMC/Ext/T", "f");
    w.add_float(float(f.time_s));
    w.end_message();
    w.begin_message("/VMC/Ext/Root/Pos", "sfffffff");
    w.add_string("root");
    transform(w, Vec3::Zero(), Quat::Identity());
    w.end_message();
  }
  for (int j = first; j < last; ++j) {
    w.begin_message("/VMC/Ext/Bone/Pos", "sfffffff");
    w.add_string(kVmcBoneNames[size_t(j)]);
    const Vec3 p = j == 0 ? f.root_w : shape.offsets[size_t(j)];
    transform(w, unity_from_model(p), unity_from_model(Quat((*f.R_local)[size_t(j)]).normalized()));
    w.end_message();
  }
}

}  // namespace psp::live
