#include "synth/dataset.h"

#include <algorithm>

#include "body/body_tables.h"
#include "body/kinematics.h"
#include "core/error.h"

namespace psp::synth {

using namespace body;

namespace {

using I64 = std::int64_t;

void push(std::vector<float>& v, const Vec3& x) {
  v.push_back(float(x.x()));
  v.push_back(float(x.y()));
  v.push_back(float(x.z()));
}

void push(std::vector<float>& v, const Mat3& R) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(float(R(r, c)));
}

// joints in the world and in the root frame, positions and velocities
void joint_arrays(const std::string& prefix, const Motion& m, std::vector<io::NpyArray>& out) {
  const auto fk = forward_kinematics(m);
  const auto vel = joint_velocities(fk, m.fps);
  const I64 n = I64(fk.size());
  std::vector<float> pw, pr, vw, vr, tr;
  for (size_t t = 0; t < fk.size(); ++t) {
    const Mat3 Rt = fk[t].R_wj[0].transpose();
    push(tr, m.root_w[t]);
    for (int j = 0; j < kNumJoints; ++j) {
      push(pw, fk[t].p_wj[size_t(j)]);
      push(pr, Vec3(Rt * (fk[t].p_wj[size_t(j)] - fk[t].p_wj[0])));
      push(vw, vel[t][size_t(j)]);
      push(vr, Vec3(Rt * vel[t][size_t(j)]));
    }
  }
  out.push_back(io::npy_f32(prefix + "trans", tr, {n, 3}));
  out.push_back(io::npy_f32(prefix + "joints_w", pw, {n, 24, 3}));
  out.push_back(io::npy_f32(prefix + "joints_r", pr, {n, 24, 3}));
  out.push_back(io::npy_f32(prefix + "vel_w", vw, {n, 24, 3}));
  out.push_back(io::npy_f32(prefix + "vel_r", vr, {n, 24, 3}));
}

void imu_arrays(const std::string& prefix, const ImuFrames& f, std::vector<io::NpyArray>& out) {
  const I64 n = f.n_frames();
  std::vector<float> ori, acc, gyr, pos;
  for (I64 t = 0; t < n; ++t)
    for (int k = 0; k < kImus; ++k) {
      push(ori, f.R_mb[size_t(t)][size_t(k)]);
      push(acc, f.acc_m[size_t(t)][size_t(k)]);
      push(gyr, f.gyro_m[size_t(t)][size_t(k)]);
      push(pos, f.pos_m[size_t(t)][size_t(k)]);
    }
  out.push_back(io::npy_f32(prefix + "imu_ori", ori, {n, 6, 3, 3}));
  out.push_back(io::npy_f32(prefix + "imu_acc", acc, {n, 6, 3}));
  out.push_back(io::npy_f32(prefix + "imu_gyro", gyr, {n, 6, 3}));
  out.push_back(io::npy_f32(prefix + "imu_pos", pos, {n, 6, 3}));
}

}  // namespace

std::vector<io::NpyArray> concat_sequences(const std::vector<std::vector<io::NpyArray>>& parts) {
  if (parts.empty()) throw Error("concat_sequences: nothing to join");
  auto frames_of = [](const std::vector<io::NpyArray>& p) -> std::int64_t {
    for (const auto& a : p)
      if (a.name == "pose_r6d" && !a.shape.empty()) return a.shape[0];
    throw Error("concat_sequences: a sequence without pose_r6d");
  };
  auto per_sequence = [](const std::string& name) {
    return name == "fps" || name == "tgt_bone_lengths" || name == "tmpl_bone_lengths" ||
           name == "tgt_height";
  };
  std::vector<io::NpyArray> out = parts[0];
  for (size_t k = 1; k < parts.size(); ++k) {
    const std::vector<io::NpyArray>& p = parts[k];
    const std::int64_t n = frames_of(p);
    if (p.size() != out.size()) throw Error("concat_sequences: the sequences have other arrays");
    for (size_t i = 0; i < out.size(); ++i) {
      io::NpyArray& o = out[i];
      const io::NpyArray& a = p[i];
      const bool same_kind = a.name == o.name && a.dtype == o.dtype &&
                             a.shape.size() == o.shape.size() &&
                             std::equal(a.shape.begin() + 1, a.shape.end(), o.shape.begin() + 1);
      if (!same_kind) throw Error("concat_sequences: " + a.name + ": another kind of array");
      if (per_sequence(a.name)) {
        if (a.bytes != o.bytes)
          throw Error("concat_sequences: " + a.name +
                      ": the sequences are of other bodies or rates");
        continue;
      }
      if (a.shape.empty() || a.shape[0] != n)
        throw Error("concat_sequences: " + a.name + ": not one row per frame");
      o.bytes.insert(o.bytes.end(), a.bytes.begin(), a.bytes.end());
      o.shape[0] += n;
    }
  }
  return out;
}

std::vector<io::NpyArray> make_sequence(const Motion& gt, const SampledBody& target,
                                        const SequenceParams& p, SequenceInfo* info) {
  ContactTranslation ct;
  const Motion tgt = replay_on_body(gt, target.shape, p.contact, &ct);
  const I64 n = gt.n_frames();
  std::vector<io::NpyArray> out;
  out.push_back(io::npy_f32("fps", {float(gt.fps)}, {1}));
  // pose: axis-angle (SMPL pose parameters) and 6D
  std::vector<float> aa, r6;
  for (I64 t = 0; t < n; ++t)
    for (int j = 0; j < kNumJoints; ++j) {
      push(aa, so3_log(gt.frame(int(t))[j]));
      const Vec6 s = r6d_from_matrix(gt.frame(int(t))[j]);
      for (int k = 0; k < 6; ++k) r6.push_back(float(s[k]));
    }
  out.push_back(io::npy_f32("pose_aa", aa, {n, 24, 3}));
  out.push_back(io::npy_f32("pose_r6d", r6, {n, 24, 6}));
  joint_arrays("tmpl_", gt, out);
  joint_arrays("tgt_", tgt, out);
  // IMU signals: the template's clean (regression targets), the target's clean or realistic
  imu_arrays("tmpl_", simulate_clean(gt, embedded_tables().template_body.imu_offsets, p.imu), out);
  long resets = 0;
  imu_arrays("tgt_",
             p.realistic_noise ? simulate_realistic(tgt, target.imu_offsets, p.seed, p.noise, p.imu,
                                                    p.eskf, &resets)
                               : simulate_clean(tgt, target.imu_offsets, p.imu),
             out);
  std::vector<std::uint8_t> contact;
  long in_contact = 0;
  for (const auto& c : ct.contact)
    for (bool b : c) {
      contact.push_back(b);
      in_contact += b;
    }
  out.push_back(io::npy_u8("contact", contact, {n, 4}));
  std::vector<float> bt, bm;
  const BoneLengths b_tgt = bone_lengths(target.shape), b_tmpl = bone_lengths(gt.shape);
  for (int k = 0; k < kNumBones; ++k) {
    bt.push_back(float(b_tgt[k]));
    bm.push_back(float(b_tmpl[k]));
  }
  out.push_back(io::npy_f32("tgt_bone_lengths", bt, {23}));
  out.push_back(io::npy_f32("tmpl_bone_lengths", bm, {23}));
  out.push_back(io::npy_f32("tgt_height", {float(target.shape.height)}, {1}));
  if (info) {
    info->frames = int(n);
    info->lifted_frames = ct.lifted_frames;
    info->filter_resets = resets;
    info->contact_fraction = n ? double(in_contact) / double(4 * n) : 0;
  }
  return out;
}

}  // namespace psp::synth
