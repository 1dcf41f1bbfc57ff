// Benchmarks: BVH parse throughput, FK per frame, retargeting per frame, BVH writing.
//   ./build/bin/psp_bench            (timings are noisy on 2-core VMs: compare runs, not machines)
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <optional>
#include <random>
#include <thread>

#include "body/body_model.h"
#include "body/kinematics.h"
#include "body/mass_properties.h"
#include "body/skinning.h"
#include "core/error.h"
#include "io/bvh.h"
#include "io/data_dir.h"
#include "io/imu_recording.h"
#include "live/live_loop.h"
#include "live/sender.h"
#include "nn/estimator.h"
#include "nn/fast_net.h"
#include "nn/rnn.h"
#include "physics/optimizer.h"
#include "physics/physics_model.h"
#include "physics/qp.h"
#include "pipeline/offline.h"
#include "pipeline/shape_estimate.h"
#include "pipeline/tracker.h"
#include "retarget/name_maps.h"
#include "retarget/retarget.h"
#include "synth/dataset.h"

namespace {

using namespace psp;

body::Motion make_motion(int n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 0.3);
  body::Motion m;
  m.fps = 60;
  m.resize(n);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < body::kNumJoints; ++j)
      m.frame(t)[j] = so3_exp(Vec3(g(rng), g(rng), g(rng)));
    m.root_w[size_t(t)] = Vec3(0, 0.95, 0.01 * t);
  }
  return m;
}

void BM_BvhParse(benchmark::State& state) {
  const std::string text = io::write_bvh(make_motion(int(state.range(0))));
  for (auto _ : state) {
    const io::SourceMotion m = io::read_bvh(TextFile::from_string("bench.bvh", text));
    benchmark::DoNotOptimize(m.R_local.data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(text.size()));
  state.counters["frames/s"] = benchmark::Counter(
      double(state.iterations()) * double(state.range(0)), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BvhParse)->Arg(600)->Arg(6000)->Unit(benchmark::kMillisecond);

void BM_BvhWrite(benchmark::State& state) {
  const body::Motion m = make_motion(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(io::write_bvh(m).size());
  state.counters["frames/s"] = benchmark::Counter(
      double(state.iterations()) * double(state.range(0)), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BvhWrite)->Arg(600)->Unit(benchmark::kMillisecond);

void BM_ForwardKinematicsFrame(benchmark::State& state) {
  const body::Motion m = make_motion(64);
  body::FkFrame fk;
  int f = 0;
  for (auto _ : state) {
    body::forward_kinematics(m.shape, m.frame(f), m.root_w[size_t(f)], fk);
    benchmark::DoNotOptimize(fk.p_wj[23].data());
    f = (f + 1) & 63;
  }
}
BENCHMARK(BM_ForwardKinematicsFrame);

void BM_RetargetPerFrame(benchmark::State& state) {
  // our own BVH read back as a generic source skeleton, retargeted through the full path
  const std::string text = io::write_bvh(make_motion(600));
  const io::SourceMotion src = io::read_bvh(TextFile::from_string("bench.bvh", text));
  const retarget::JointMap map = retarget::detect_joint_map(src.skeleton);
  for (auto _ : state) {
    const body::Motion out = retarget::retarget_motion(src, map, body::template_body());
    benchmark::DoNotOptimize(out.root_w.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(double(state.iterations()) * 600, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RetargetPerFrame)->Unit(benchmark::kMillisecond);

// one sequence of 600 frames (10 s): replay on a body, IMU signals for both bodies, labels
void BM_SynthSequence(benchmark::State& state) {
  const body::Motion gt = make_motion(600);
  const synth::SampledBody b = synth::sample_body({}, 1, 0);
  synth::SequenceParams p;
  p.realistic_noise = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(synth::make_sequence(gt, b, p).size());
  state.counters["x_real_time"] =
      benchmark::Counter(10.0 * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthSequence)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// a QP of the size of PIP's reduced contact problem (deps_eval 3: n = 99, 44 inequalities)
void BM_QpReducedContactSize(benchmark::State& state) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const int n = 99, mi = 44;
  Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return g(rng); });
  const Eigen::MatrixXd G = M * M.transpose() / n + 1e-2 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(n, [&] { return g(rng); });
  const Eigen::MatrixXd Ci = Eigen::MatrixXd::NullaryExpr(n, mi, [&] { return g(rng); });
  const Eigen::VectorXd bi = Eigen::VectorXd::NullaryExpr(mi, [&] { return std::abs(g(rng)); });
  const std::vector<int> warm =
      state.range(0)
          ? physics::solve_qp(G, a, Eigen::MatrixXd(n, 0), Eigen::VectorXd(0), Ci, bi).active
          : std::vector<int>{};
  int active = 0, iterations = 0;
  for (auto _ : state) {
    const physics::QpResult r =
        physics::solve_qp(G, a, Eigen::MatrixXd(n, 0), Eigen::VectorXd(0), Ci, bi, {}, warm);
    active = int(r.active.size());
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.x.data());
  }
  state.counters["active"] = active;
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_QpReducedContactSize)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);  // cold, warm

// M(q) and h(q, qdot) of the template body in MuJoCo, a new pose each call
void BM_MassMatrixAndBias(benchmark::State& state) {
  const body::BodyTables& t = body::embedded_tables();
  const physics::PhysicsModel m(t.template_body.shape, t.template_segments);
  physics::PhysicsState s(m);
  const body::Motion mo = make_motion(64);
  Eigen::MatrixXd M;
  Eigen::VectorXd h;
  int f = 0;
  for (auto _ : state) {
    physics::set_pose(m, s, mo.frame(f), mo.root_w[size_t(f)]);
    physics::mass_matrix_and_bias(m, s, M, h);
    benchmark::DoNotOptimize(h.data());
    f = (f + 1) & 63;
  }
}
BENCHMARK(BM_MassMatrixAndBias)->Unit(benchmark::kMicrosecond);

// one optimizer frame: standing on both feet (8 contact points, 44 inequalities)
void BM_OptimizerStepStanding(benchmark::State& state) {
  const body::BodyTables& t = body::embedded_tables();
  const physics::PhysicsModel m(t.template_body.shape, t.template_segments);
  physics::OptimizerState s(m);
  std::array<Mat3, body::kNumJoints> rest;
  rest.fill(Mat3::Identity());
  physics::optimizer_reset(m, s, rest.data(), Vec3::Zero());
  std::array<Vec3, body::kNumJoints> v0;
  v0.fill(Vec3::Zero());
  physics::FrameInput in;
  in.R_local_ref = rest.data();
  in.v_ref = &v0;
  in.contact[0] = in.contact[1] = 1;
  physics::FrameOutput out;
  for (auto _ : state) physics::optimizer_step(m, {}, s, in, out);
  state.counters["qp_iterations"] = out.qp_iterations;
}
BENCHMARK(BM_OptimizerStepStanding)->Unit(benchmark::kMicrosecond);

// one streaming step of an RNN block, 1 thread (deps_eval 1); args: hidden, layers
void BM_RnnStep(benchmark::State& state) {
  nn::set_threads(1);
  nn::RnnConfig c;
  c.in = 41;  // R_a's input
  c.out = 18;
  c.hidden = int(state.range(0));
  c.layers = int(state.range(1));
  const nn::Rnn net(c);
  nn::RnnStream s;
  std::vector<float> x(size_t(c.in), 0.1f), y(size_t(c.out));
  for (auto _ : state) {
    net.step(s, x.data(), y.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_RnnStep)
    ->Args({128, 2})
    ->Args({256, 2})
    ->Args({512, 4})
    ->Unit(benchmark::kMicrosecond);

// MPFB2 benchmarks need the data folder; they report an error (and skip) without it
std::shared_ptr<const body::Mpfb2Assets> assets_or_null() {
  static std::shared_ptr<const body::Mpfb2Assets> a =
      []() -> std::shared_ptr<const body::Mpfb2Assets> {
    try {
      return body::Mpfb2Assets::load(io::resolve_data_dir() + "/body/mpfb2");
    } catch (const Error&) {
      return nullptr;
    }
  }();
  return a;
}

void BM_BuildBody(benchmark::State& state) {
  const auto a = assets_or_null();
  if (!a) return state.SkipWithError("no ../shared/data");
  body::BodyParams p;
  p.age_years = 6;
  p.sex = 'f';
  p.height_cm = state.range(0) ? 115 : 0;  // with / without the height solve
  for (auto _ : state) benchmark::DoNotOptimize(body::build_body(*a, p).shape.height);
}
BENCHMARK(BM_BuildBody)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_MassProperties(benchmark::State& state) {
  const auto a = assets_or_null();
  if (!a) return state.SkipWithError("no ../shared/data");
  const body::BodyModel m = body::build_body(*a, {});
  for (auto _ : state) benchmark::DoNotOptimize(body::mass_properties(m.mesh, m.shape).mass);
}
BENCHMARK(BM_MassProperties)->Unit(benchmark::kMillisecond);

void BM_SkinningPerFrame(benchmark::State& state) {
  const auto a = assets_or_null();
  if (!a) return state.SkipWithError("no ../shared/data");
  const body::BodyModel m = body::build_body(*a, {});
  const body::Motion mo = make_motion(64);
  std::vector<Vec3> out(m.mesh.rest.size());
  int f = 0;
  for (auto _ : state) {
    body::pose_mesh(m, mo.frame(f), mo.root_w[size_t(f)], out);
    benchmark::DoNotOptimize(out.data());
    f = (f + 1) & 63;
  }
  state.counters["vertices"] = double(out.size());
}
BENCHMARK(BM_SkinningPerFrame)->Unit(benchmark::kMicrosecond);

}  // namespace

// the same step with the Eigen inference used at run time (nn/fast_net.h); args: hidden, layers
void BM_FastLstmStep(benchmark::State& state) {
  nn::RnnConfig c;
  c.in = 41;
  c.out = 18;
  c.hidden = int(state.range(0));
  c.layers = int(state.range(1));
  const std::string path = "/tmp/psp_bench_fast.npz";
  nn::Rnn(c).export_npz(path);
  const nn::FastNet net = nn::load_fast_net(path);
  nn::FastState s = nn::make_state(net);
  std::vector<float> x(size_t(c.in), 0.1f), y(size_t(c.out));
  for (auto _ : state) {
    nn::fast_step(net, s, x.data(), y.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_FastLstmStep)
    ->Args({128, 2})
    ->Args({256, 2})
    ->Args({512, 3})
    ->Args({512, 4})
    ->Unit(benchmark::kMicrosecond);

// every shipped network (models/), one step each, 1 thread; arg: the index in the list
const std::vector<std::string>& shipped_nets() {
  static const std::vector<std::string> names = {
      "ra",       "rv",       "pip_leaf",  "pip_joint", "pip_rot", "pip_vel",    "pip_contact",
      "pnp_fict", "pnp_leaf", "pnp_joint", "pnp_rot",   "pnp_vel", "pnp_contact"};
  return names;
}
void BM_ShippedNetStep(benchmark::State& state) {
  const std::string& name = shipped_nets()[size_t(state.range(0))];
  nn::FastNet net;
  try {
    net = nn::load_fast_net(io::resolve_model_dir() + "/" + name + ".npz");
  } catch (const Error& e) {
    return state.SkipWithError(e.what());
  }
  state.SetLabel(fmt::format("{} {}x{}", name, net.config.layers, net.config.hidden));
  nn::FastState s = nn::make_state(net);
  std::vector<float> x(size_t(net.config.in), 0.1f), y(size_t(net.config.out), 0.0f);
  nn::fast_reset(net, s, y.data());
  for (auto _ : state) {
    nn::fast_step(net, s, x.data(), y.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_ShippedNetStep)->DenseRange(0, 12)->Unit(benchmark::kMicrosecond);

// a whole estimator frame (all its networks, pose assembly, FK), shipped weights; 0 = PIP, 1 = PNP
void BM_EstimatorStep(benchmark::State& state) {
  const nn::EstimatorKind kind = state.range(0) ? nn::EstimatorKind::pnp : nn::EstimatorKind::pip;
  nn::EstimatorModel m;
  try {
    m = nn::load_estimator(io::resolve_model_dir(), kind);
  } catch (const Error& e) {
    return state.SkipWithError(e.what());
  }
  state.SetLabel(state.range(0) ? "pnp" : "pip");
  nn::EstimatorState s = nn::make_state(m);
  ImuFrame f;
  for (int i = 0; i < kImus; ++i) {
    f.R_mb[size_t(i)] = so3_exp(Vec3(0.1, 0.2 * i, 0.3));
    f.acc_m[size_t(i)] = Vec3(0.5, -0.2, 0.1 * i);
    f.gyro_m[size_t(i)] = Vec3(0.1, 0.0, -0.1);
  }
  nn::EstimatorOutput out;
  for (auto _ : state) {
    nn::estimator_step(m, s, f, out);
    benchmark::DoNotOptimize(out.R_local.data());
  }
}
BENCHMARK(BM_EstimatorStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// the whole tracker frame with the shipped networks, 1 thread; arg: 0 pip, 1 pnp, 2 pnp+r, 3 psp;
// second arg 1 = with physics; third 1 = the method's own mirror averaging (psp's on), 0 = off.
// A 110 cm child (paper Eq. 1 body).
void BM_TrackerStep(benchmark::State& state) {
  pipeline::TrackerParams p;
  p.method = pipeline::Method(state.range(0));
  p.physics = state.range(1) != 0;
  if (state.range(2) == 0) p.mirror_average = false;
  body::BodySpec spec;
  spec.height_m = 1.1;
  std::unique_ptr<pipeline::TrackerModel> m;
  try {
    m = std::make_unique<pipeline::TrackerModel>(io::resolve_model_dir(), body::make_body(spec), p);
  } catch (const Error& e) {
    return state.SkipWithError(e.what());
  }
  state.SetLabel(std::string(pipeline::method_name(p.method)) + (p.physics ? "" : " no physics") +
                 (m->mirrors() ? " mirrored" : ""));
  pipeline::TrackerState s = pipeline::make_state(*m);
  pipeline::TrackerOutput out;
  ImuFrame f;
  int t = 0;
  for (auto _ : state) {
    for (int i = 0; i < kImus; ++i) {  // a gentle sway, so that the physics has work to do
      f.R_mb[size_t(i)] = so3_exp(Vec3(0.05 * std::sin(0.05 * t), 0, 0));
      f.acc_m[size_t(i)] = Vec3(0.2 * std::sin(0.05 * t), 0, 0);
      f.gyro_m[size_t(i)] = Vec3(0.05 * std::cos(0.05 * t), 0, 0);
    }
    ++t;
    pipeline::tracker_step(*m, s, f, out);
    benchmark::DoNotOptimize(out.root_w.data());
  }
}
BENCHMARK(BM_TrackerStep)
    ->Args({0, 1, 1})
    ->Args({1, 1, 1})
    ->Args({2, 1, 1})
    ->Args({3, 1, 1})
    ->Args({3, 0, 1})
    ->Args({3, 1, 0})
    ->Unit(benchmark::kMicrosecond);

// the stature estimate's per-frame cost (issue 18): the kinematic network and the band-pass
// filters with the shipped models/kin.npz + shape_calibration.json, 1 thread
void BM_ShapeStep(benchmark::State& state) {
  std::optional<pipeline::ShapeModel> m;
  try {
    m = pipeline::load_shape_model(io::resolve_model_dir(), 60);
  } catch (const Error& e) {
    return state.SkipWithError(e.what());
  }
  pipeline::ShapeState s = pipeline::make_shape_state(*m);
  ImuFrame f;
  int t = 0;
  for (auto _ : state) {
    for (int i = 0; i < kImus; ++i) {
      f.R_mb[size_t(i)] = so3_exp(Vec3(0.5 * std::sin(0.05 * t), 0, 0));
      f.acc_m[size_t(i)] = Vec3(2 * std::sin(0.05 * t), 0, 0);
      f.gyro_m[size_t(i)] = Vec3(1.5 * std::cos(0.05 * t), 0, 0);
    }
    ++t;
    pipeline::shape_step(*m, s, f);
    benchmark::DoNotOptimize(s.e_mm.data());
  }
}
BENCHMARK(BM_ShapeStep)->Unit(benchmark::kMicrosecond);

// issue 8's latency goal: from the arrival of the datagram that completes a frame to the VMC
// bundle sent, median and p99 over 10 s of the demo recording streamed over loopback UDP at real
// rate (psp send's code on a second thread, the tracker on this one; psp on the child's body).
void BM_LiveDatagramToVmc(benchmark::State& state) {
  io::ImuRecording rec;
  std::unique_ptr<pipeline::TrackerModel> m;
  try {
    rec = io::read_imu_recording(io::repo_file("samples/demo_child.npz"));
    m = std::make_unique<pipeline::TrackerModel>(
        io::resolve_model_dir(), body::choose_body({}, io::recorded_wearer(rec)).body,
        pipeline::TrackerParams{});
  } catch (const Error& e) {
    return state.SkipWithError(e.what());
  }
  live::LiveSummary s;
  for (auto _ : state) {
    live::NativeUdpSource src(0);
    net::UdpSocket sink(
        0, "127.0.0.1");  // the VMC receiver (never read: the kernel drops the overflow)
    live::LiveParams p;
    p.status_period_s = 0;
    p.idle_stop_s = 0.5;
    p.vmc = "127.0.0.1:" + std::to_string(sink.port());
    live::LiveControl ctl;
    live::SendParams sp;
    sp.per_sample = state.range(0) != 0;
    std::thread sender(
        [&] { live::send_recording(rec, "udp:127.0.0.1:" + std::to_string(src.port()), sp); });
    s = live::run_live(*m, src, live::SensorMap{}, std::nullopt, p, ctl);
    sender.join();
  }
  state.counters["median_us"] = s.median_us;
  state.counters["p99_us"] = s.p99_us;
  state.counters["frames"] = double(s.frames);
  state.SetLabel(state.range(0) ? "one datagram per sample" : "one datagram per frame");
}
BENCHMARK(BM_LiveDatagramToVmc)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);
