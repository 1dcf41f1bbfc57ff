// Benchmarks: BVH parse throughput, FK per frame, retargeting per frame, BVH writing.
//   ./build/bin/psp_bench            (timings are noisy on 2-core VMs: compare runs, not machines)
#include <benchmark/benchmark.h>

#include <random>

#include "body/kinematics.h"
#include "io/bvh.h"
#include "io/name_maps.h"
#include "io/retarget.h"

namespace {

using namespace psp;

body::Motion make_motion(int n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 0.3);
  body::Motion m;
  m.fps = 60;
  m.resize(n);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < body::kNumJoints; ++j) m.frame(t)[j] = so3_exp(Vec3(g(rng), g(rng), g(rng)));
    m.root_w[size_t(t)] = Vec3(0, 0.95, 0.01 * t);
  }
  return m;
}

void BM_BvhParse(benchmark::State& state) {
  const std::string text = io::write_bvh(make_motion(int(state.range(0))));
  for (auto _ : state) {
    const io::SourceMotion m = io::read_bvh(io::TextFile::from_string("bench.bvh", text));
    benchmark::DoNotOptimize(m.R_local.data());
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(text.size()));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()) * double(state.range(0)),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BvhParse)->Arg(600)->Arg(6000)->Unit(benchmark::kMillisecond);

void BM_BvhWrite(benchmark::State& state) {
  const body::Motion m = make_motion(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(io::write_bvh(m).size());
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()) * double(state.range(0)),
                                                  benchmark::Counter::kIsRate);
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
  const io::SourceMotion src = io::read_bvh(io::TextFile::from_string("bench.bvh", text));
  const io::JointMap map = io::detect_joint_map(src.skeleton);
  for (auto _ : state) {
    const body::Motion out = io::retarget(src, map, body::template_body());
    benchmark::DoNotOptimize(out.root_w.data());
  }
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()) * 600, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RetargetPerFrame)->Unit(benchmark::kMillisecond);

}  // namespace
