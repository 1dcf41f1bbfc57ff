#include "train/sequences.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "body/body_tables.h"
#include "body/skeleton.h"
#include "core/biquad.h"
#include "core/error.h"
#include "core/flat.h"
#include "nn/estimator.h"
#include "pipeline/tracker.h"
#include "synth/imu_sim.h"

namespace psp::train {

using namespace nn;
using synth::SynthClip;

namespace {

// the PNP leaf-site trajectory of a clip (root frame), and the fictitious part of the measured
// relative accelerations: fict = R^T (a_i - a_root) - d2/dt2 p_rb (digest 1.5 [derived])
void pnp_leaf_kinematics(const SynthClip& c, std::vector<std::array<float, 15>>& p_rb,
                         std::vector<std::array<float, 15>>& fict) {
  const int T = c.frames;
  p_rb.resize(size_t(T));
  fict.resize(size_t(T));
  std::array<std::vector<Vec3>, 5> p, p_dd;
  for (int t = 0; t < T; ++t) {
    leaf_imu_positions(c.tmpl_imu_pos[size_t(t)], c.tmpl_imu[size_t(t)].R_mb[kRootImu],
                       p_rb[size_t(t)].data());
    for (int i = 0; i < 5; ++i) p[size_t(i)].push_back(vec_from(&p_rb[size_t(t)][size_t(3 * i)]));
  }
  // the simulator's own second difference (docs/synth.md), so that it cancels exactly
  for (int i = 0; i < 5; ++i)
    p_dd[size_t(i)] =
        synth::free_acceleration(p[size_t(i)], c.fps, synth::ImuSimParams{}.acc_smoothing);
  for (int t = 0; t < T; ++t) {
    const ImuFrame& f = c.tmpl_imu[size_t(t)];
    const Mat3 Rt = f.R_mb[kRootImu].transpose();
    for (int i = 0; i < 5; ++i) {
      const Vec3 rel = Rt * (f.acc_m[size_t(i)] - f.acc_m[kRootImu]);
      put(Vec3((rel - p_dd[size_t(i)][size_t(t)]) / kPnpFictScale),
          &fict[size_t(t)][size_t(3 * i)]);
    }
  }
}

void joints_flat(const std::array<Vec3, body::kNumJoints>& j, float* x69) {
  for (int k = 1; k < body::kNumJoints; ++k) put(j[size_t(k)], x69 + 3 * (k - 1));
}

// the band-passed kinematic targets, appended to y: every channel filtered from the clip's start
void kin_band_targets(const SynthClip& c, const std::array<double, 2>& band_hz,
                      std::vector<float>& y) {
  const BandPass q = band_pass(band_hz[0], band_hz[1], c.fps);
  std::array<BandPassState, 15> st{};
  float a[15];
  for (int t = 0; t < c.frames; ++t) {
    relative_acc(c.tmpl_imu[size_t(t)], a);
    for (int k = 0; k < 15; ++k) y.push_back(float(band_step(q, st[size_t(k)], double(a[k]))));
  }
}

}  // namespace

namespace {
// a generator seeded by the clip's file name and `seed` (FNV-1a): the same every epoch, and the
// same wherever the data folder lives
std::mt19937_64 clip_rng(const SynthClip& c, std::uint64_t seed) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull;
  for (unsigned char ch : std::filesystem::path(c.path).filename().string())
    h = (h ^ ch) * 0x100000001B3ull;
  return std::mt19937_64(h);
}
}  // namespace

SensorGap sensor_gap(const SynthClip& c, const SequenceOptions& o) {
  SensorGap g;
  if (o.gap_fraction <= 0 || c.frames < 4) return g;
  std::mt19937_64 rng = clip_rng(c, o.gap_seed);
  if (std::uniform_real_distribution<double>(0, 1)(rng) >= o.gap_fraction) return g;
  static_assert(kRootImu == kImus - 1, "the sites drawn are those before the pelvis");
  g.site = std::uniform_int_distribution<int>(0, kImus - 2)(rng);
  const double len_s = std::uniform_real_distribution<double>(o.gap_s[0], o.gap_s[1])(rng);
  g.frames = std::clamp(int(std::lround(len_s * c.fps)), 1, c.frames - 2);
  g.first = std::uniform_int_distribution<int>(1, c.frames - 1 - g.frames)(rng);
  return g;
}

std::vector<ImuFrame> live_inputs(const SynthClip& c, const SequenceOptions& o) {
  std::vector<ImuFrame> in = c.tgt_imu;
  const SensorGap gap = sensor_gap(c, o);
  if (o.hold_rate > 0) {
    constexpr int kMaxHold = 6;  // AssemblerParams::max_hold_frames
    std::mt19937_64 rng = clip_rng(c, o.gap_seed + 0x5851F42D4C957F2Dull);  // apart from the gap's
    std::bernoulli_distribution missing(std::min(o.hold_rate, 1.0));
    std::array<int, kImus> held{};
    for (int t = 1; t < c.frames; ++t)
      for (int i = 0; i < kImus; ++i) {
        const size_t u = size_t(t), k = size_t(i);
        if (!missing(rng) || held[k] >= kMaxHold) {
          held[k] = 0;
          continue;
        }
        const ImuFrame& last = in[u - 1];  // the fresh sample, or the hold before this frame
        const Vec3 w = last.gyro_m[k];
        in[u].R_mb[k] = so3_exp(w / c.fps) * last.R_mb[k];
        in[u].acc_m[k] = last.acc_m[k];
        in[u].gyro_m[k] = w;
        ++held[k];
      }
  }
  for (int t = gap.first; t < gap.first + gap.frames; ++t) {  // lost: last orientation, no motion
    const size_t k = size_t(gap.site);
    in[size_t(t)].R_mb[k] = in[size_t(gap.first - 1)].R_mb[k];
    in[size_t(t)].acc_m[k].setZero();
    in[size_t(t)].gyro_m[k].setZero();
  }
  return in;
}

std::vector<std::array<float, 69>> upstream_joints(const EstimatorModel& m, const SynthClip& c,
                                                   const std::vector<ImuFrame>& in) {
  if (m.kind != EstimatorKind::pnp)
    throw Error("upstream estimates: a PNP-style estimator expected");
  if (in.size() != size_t(c.frames)) throw Error("upstream estimates: " + c.path + ": frame count");
  EstimatorState s = make_state(m);
  if (c.frames) estimator_reset(m, s, c.R_local[0].data());
  EstimatorOutput out;
  std::vector<std::array<float, 69>> j(size_t(c.frames));
  for (int t = 0; t < c.frames; ++t) {
    estimator_step(m, s, in[size_t(t)], out);
    pose_joints69(m, out.R_local.data(), j[size_t(t)].data());
  }
  return j;
}

body::UserBody retarget_body(const SynthClip& c) {
  body::UserBody u;
  const double h = c.tgt_height > 0 ? c.tgt_height : body::template_body().height;
  u.shape = body::scale_to_height(body::template_body(), h);
  u.segments = body::template_segments_at(h);
  u.b = c.tgt_b;
  return u;
}

std::vector<std::array<float, 72>> upstream_rv_inputs(
    const std::shared_ptr<const pipeline::TrackerNetworks>& nets, const SynthClip& c,
    const std::vector<ImuFrame>& in) {
  if (!nets || nets->method != pipeline::Method::pnp_r)
    throw Error("upstream R_v inputs: networks loaded for pnp+r expected");
  if (in.size() != size_t(c.frames))
    throw Error("upstream R_v inputs: " + c.path + ": frame count");
  pipeline::TrackerParams p;
  p.method = pipeline::Method::pnp_r;
  p.physics = false;
  const pipeline::TrackerModel m(nets, retarget_body(c), p);
  pipeline::TrackerState s = pipeline::make_state(m);
  if (c.frames) pipeline::tracker_reset(m, s, c.R_local[0].data());
  pipeline::TrackerOutput out;
  static_assert(3 * body::kNumJoints == 72, "R_v's velocity inputs: 24 joints x 3");
  std::vector<std::array<float, 72>> v(size_t(c.frames));
  for (int t = 0; t < c.frames; ++t) {
    pipeline::tracker_step(m, s, in[size_t(t)], out);
    std::copy_n(s.rv_in.begin(), v[size_t(t)].size(), v[size_t(t)].begin());  // the velocities
  }
  return v;
}

Sequence make_sequence(SubNet net, const SynthClip& c, const SequenceOptions& o) {
  Sequence s;
  s.frames = c.frames;
  const SubNetSpec spec = subnet_spec(net);
  s.x.reserve(size_t(c.frames) * size_t(spec.config.in));
  s.y.reserve(size_t(c.frames) * size_t(spec.config.out));
  std::vector<std::array<float, 15>> p_rb, fict;
  if (net == SubNet::pnp_fict || net == SubNet::pnp_leaf || net == SubNet::pnp_joint)
    pnp_leaf_kinematics(c, p_rb, fict);
  float imu72[72], j69[69], r90[90], v72[72], buf[108];
  PnpStatic st, prev;
  KinInputState kin_state;
  const bool as_live = o.hold_rate > 0 || sensor_gap(c, o).frames > 0;
  const std::vector<ImuFrame> live = as_live ? live_inputs(c, o) : std::vector<ImuFrame>{};
  const bool upstream = o.upstream && (net == SubNet::pnp_vel || net == SubNet::pnp_contact);
  const std::vector<std::array<float, 69>> up =
      upstream ? upstream_joints(*o.upstream, c, as_live ? live : c.tgt_imu)
               : std::vector<std::array<float, 69>>{};
  const std::vector<std::array<float, 72>> up_rv =
      net == SubNet::rv && o.upstream_rv
          ? upstream_rv_inputs(o.upstream_rv, c, as_live ? live : c.tgt_imu)
          : std::vector<std::array<float, 72>>{};
  for (int t = 0; t < c.frames; ++t) {
    const ImuFrame& in = as_live ? live[size_t(t)] : c.tgt_imu[size_t(t)];
    const auto& jr = c.tmpl_joints_r[size_t(t)];
    joints_flat(jr, j69);
    if (upstream)
      for (int k = 0; k < 69; ++k)
        j69[k] += float(o.upstream_gain) * (up[size_t(t)][size_t(k)] - j69[k]);
    switch (net) {
      case SubNet::ra:
        for (int i = 0; i < kImus; ++i)
          for (int k = 0; k < 3; ++k) {
            s.x.push_back(float(in.acc_m[size_t(i)][k]) / kRaAccScale);
            s.y.push_back(float(c.tmpl_imu[size_t(t)].acc_m[size_t(i)][k]) / kRaAccScale);
          }
        append(s.x, c.tgt_b.data(), 23);
        break;
      case SubNet::rv:
        for (int j = 0; j < body::kNumJoints; ++j)
          for (int k = 0; k < 3; ++k) {
            const float truth = float(c.tmpl_vel_r[size_t(t)][size_t(j)][k]) / kRvVelScale;
            s.x.push_back(up_rv.empty()
                              ? truth
                              : truth + float(o.upstream_gain) *
                                            (up_rv[size_t(t)][size_t(3 * j + k)] - truth));
            s.y.push_back(float(c.tgt_vel_r[size_t(t)][size_t(j)][k]) / kRvVelScale);
          }
        append(s.x, c.tgt_b.data(), 23);
        break;
      case SubNet::pip_leaf:
      case SubNet::pip_joint:
      case SubNet::pip_rot:
      case SubNet::pip_vel:
      case SubNet::pip_contact: {
        pip_imu_input(in, imu72);
        append(s.x, imu72, 72);
        float leaf[15];
        for (int i = 0; i < 5; ++i) put(jr[size_t(kLeafJoints[size_t(i)])], leaf + 3 * i);
        if (net == SubNet::pip_leaf) {
          append(s.y, leaf, 15);
        } else if (net == SubNet::pip_joint) {
          append(s.x, leaf, 15);
          append(s.y, j69, 69);
        } else {
          append(s.x, j69, 69);
          if (net == SubNet::pip_rot) {
            reduced_r6d(c.R_local[size_t(t)], r90);
            append(s.y, r90, 90);
          } else if (net == SubNet::pip_vel) {
            for (int j = 0; j < body::kNumJoints; ++j)
              put(Vec3(c.tmpl_vel_r[size_t(t)][size_t(j)] / kPipVelScale), v72 + 3 * j);
            append(s.y, v72, 72);
          } else {
            append(s.y, c.foot_contact[size_t(t)].data(), 2);
          }
        }
        break;
      }
      case SubNet::kin:  // the same pose on the template: its relative accelerations
        kin_input(in, c.fps, kin_state, buf, o.kin_ratios);
        append(s.x, buf, o.kin_ratios ? kKinInputsRatios : kKinInputs);
        relative_acc(c.tmpl_imu[size_t(t)], buf);
        append(s.y, buf, 15);
        break;
      default: {  // PNP
        pnp_static(in, st);
        const float* leafR = &st.R_sta[0];  // the five leaf orientations, R_sta[0..44]
        if (net == SubNet::pnp_fict) {
          // as at inference: p_rb and v_rb are the previous frame's (PL-A runs before PL-s1)
          const Vec3 w_dot = t ? Vec3((st.w_rr - prev.w_rr) * c.fps) : Vec3::Zero();
          const size_t a = size_t(std::max(t - 1, 0)), b = size_t(std::max(t - 2, 0));
          float v15[15];
          for (int k = 0; k < 15; ++k)
            v15[k] = float((p_rb[a][size_t(k)] - p_rb[b][size_t(k)]) * c.fps);
          pnp_fict_input(st, w_dot, v15, p_rb[a].data(), buf);
          append(s.x, buf, 108);
          append(s.y, fict[size_t(t)].data(), 15);
        } else if (net == SubNet::pnp_leaf) {
          pnp_dyn_acc(st, fict[size_t(t)].data(), buf);  // the true fictitious part removed
          append(s.x, buf, 15);
          append(s.x, leafR, 45);
          append(s.y, p_rb[size_t(t)].data(), 15);
        } else if (net == SubNet::pnp_joint) {
          append(s.x, leafR, 45);
          append(s.x, p_rb[size_t(t)].data(), 15);
          append(s.y, j69, 69);
        } else if (net == SubNet::pnp_rot) {
          append(s.x, leafR, 45);
          append(s.x, j69, 69);
          reduced_r6d(c.R_local[size_t(t)], r90);
          append(s.y, r90, 90);
        } else {
          append(s.x, st.a_sta.data(), 18);
          append(s.x, st.R_sta.data(), 54);
          put(Vec3(st.w_rr / kPnpGyroScale), buf);
          append(s.x, buf, 3);
          append(s.x, j69, 69);
          if (net == SubNet::pnp_vel) {
            for (int j = 0; j < body::kNumJoints; ++j)
              put(Vec3(c.tmpl_vel_r[size_t(t)][size_t(j)] / kPnpVelScale), v72 + 3 * j);
            append(s.y, v72, 72);
          } else {
            append(s.y, c.foot_contact[size_t(t)].data(), 2);
          }
        }
        prev = st;
        break;
      }
    }
  }
  if (net == SubNet::kin && (o.kin_band_hz[0] > 0 || o.kin_band_hz[1] > 0)) {
    s.y.clear();
    kin_band_targets(c, o.kin_band_hz, s.y);
  }
  return s;
}

}  // namespace psp::train
