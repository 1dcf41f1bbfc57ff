// The recurrent block: it learns, streams exactly like whole sequences, and survives save / load.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <thread>

#include "body/kinematics.h"
#include "core/biquad.h"
#include "core/error.h"
#include "eval/track_eval.h"
#include "io/npz.h"
#include "nn/distributed.h"
#include "nn/estimator.h"
#include "nn/fast_net.h"
#include "nn/rnn.h"
#include "nn/sequence_source.h"
#include "pipeline/mirror.h"
#include "pipeline/tracker.h"
#include "synth/dataset.h"
#include "synth/synth_clip.h"
#include "template_clip.h"
#include "test_util.h"
#include "train/sequences.h"

// counts heap allocations while armed (the per-frame path must make none)
static std::atomic<bool> g_count_allocs{false};
static std::atomic<long> g_allocs{0};
void* operator new(std::size_t n) {
  if (g_count_allocs) ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace psp::nn {
namespace {

// a short synthetic clip: y is a delayed, mixed copy of x (needs memory, so the LSTM matters)
Sequence toy(int frames, int in, int out, int seed) {
  Sequence s;
  s.frames = frames;
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < in; ++k) s.x.push_back(float(std::sin(0.1 * t * (k + 1) + seed)));
    for (int k = 0; k < out; ++k)
      s.y.push_back(0.5f * s.x[size_t(std::max(t - 2, 0) * in + k % in)]);
  }
  return s;
}

// a one-layer LSTM without dropout: small enough to train in a test
RnnConfig small_lstm(int in, int out, int hidden) {
  RnnConfig c;
  c.in = in, c.out = out, c.hidden = hidden, c.layers = 1, c.dropout = 0;
  return c;
}

TEST(Rnn, TinyNetworkOverfitsAShortClip) {
  RnnConfig c = small_lstm(4, 3, 32);
  Rnn net(c, 3);
  const std::vector<Sequence> data = {toy(60, 4, 3, 0), toy(60, 4, 3, 1)};
  TrainParams p;
  p.epochs = 400;
  p.batch = 2;
  p.window = 60;
  p.lr = 1e-2;
  const TrainSummary s = net.train(data, p);
  EXPECT_LT(s.last_loss, s.first_loss / 100) << s.brief();
}

// Data parallel (issue 19). One rank of a job, started the way PyTorch jobs are (RANK,
// WORLD_SIZE, MASTER_ADDR, MASTER_PORT): skipped unless PSP_DDP_OUT names where it writes its
// network's outputs on a probe sequence (the test below starts it twice as separate processes).
std::vector<Sequence> ddp_data() {
  std::vector<Sequence> data;
  for (int k = 0; k < 8; ++k) data.push_back(toy(40 + 5 * k, 4, 3, k));
  return data;
}
RnnConfig ddp_config(const std::string& kind) {
  RnnConfig c;
  c.kind = kind == "mlp" ? NetKind::mlp : NetKind::lstm;
  c.in = 4, c.out = 3, c.hidden = 16, c.layers = 2, c.dropout = 0;
  return c;
}
TrainParams ddp_params(int batch) {
  TrainParams p;
  p.epochs = 3, p.window = 30, p.lr = 1e-2, p.progress = false, p.threads = 1, p.batch = batch;
  return p;
}

TEST(DistributedRank, TrainsItsSliceAndWritesItsOutputs) {
  const char* out = std::getenv("PSP_DDP_OUT");
  if (!out) GTEST_SKIP() << "a rank of DistributedJob's test (PSP_DDP_OUT unset)";
  const DistributedParams dp = distributed_from_env();
  ProcessGroup g(dp);
  Rnn net(ddp_config(std::getenv("PSP_DDP_KIND")), dp.rank == 0 ? 7 : 99);  // rank 1: elsewhere
  TrainParams p = ddp_params(2);
  p.group = &g;
  net.train(ddp_data(), p);
  const Sequence probe = toy(50, 4, 3, 11);
  const std::vector<float> y = net.run(probe.x, probe.frames);
  std::ofstream(out, std::ios::binary)
      .write(reinterpret_cast<const char*>(y.data()), std::streamsize(y.size() * sizeof(float)));
  g.barrier();
}

// 2 ranks on 127.0.0.1 (two processes) with batch 2 end with the same weights as 1 process with
// batch 4, for an LSTM block and a small MLP; rank 1 starts from other weights (rank 0's are
// broadcast). Dropout and input noise off (their random draws differ with the batch split).
TEST(DistributedJob, TwoRanksWithBatchBEqualOneProcessWithBatch2B) {
  const Sequence probe = toy(50, 4, 3, 11);
  const std::string dir = ::testing::TempDir();
  int port = 29500 + int(::getpid() % 3000);
  for (const std::string kind : {"lstm", "mlp"}) {
    Rnn single(ddp_config(kind), 7);
    const TrainSummary s1 = single.train(ddp_data(), ddp_params(4));
    const std::vector<float> ref = single.run(probe.x, probe.frames);
    ++port;
    std::vector<std::thread> ranks;
    int rc[2] = {-1, -1};
    for (int r = 0; r < 2; ++r)
      ranks.emplace_back([&, r] {
        const std::string cmd = "RANK=" + std::to_string(r) +
                                " WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 " +
                                "MASTER_PORT=" + std::to_string(port) + " PSP_DDP_KIND=" + kind +
                                " PSP_DDP_OUT=" + dir + "/ddp_" + kind + std::to_string(r) + " " +
                                PSP_NN_TESTS + " --gtest_filter=DistributedRank.* > " + dir +
                                "/ddp_" + kind + std::to_string(r) + ".log 2>&1";
        rc[r] = std::system(cmd.c_str());
      });
    for (auto& t : ranks) t.join();
    ASSERT_EQ(rc[0], 0);
    ASSERT_EQ(rc[1], 0);
    double worst = 0;
    for (int r = 0; r < 2; ++r) {
      std::vector<float> y(ref.size());
      std::ifstream(dir + "/ddp_" + kind + std::to_string(r), std::ios::binary)
          .read(reinterpret_cast<char*>(y.data()), std::streamsize(y.size() * sizeof(float)));
      for (size_t i = 0; i < ref.size(); ++i)
        worst = std::max(worst, double(std::abs(y[i] - ref[i])));
    }
    std::printf(
        "[ ddp ] %s 2 x 16, %d steps: 2 ranks x batch 2 vs 1 x batch 4: outputs within %.2g\n",
        kind.c_str(), s1.steps, worst);
    EXPECT_LT(worst, 1e-4);
  }
}

// A rank of DistributedJob.AKilledRankEndsTheOtherAndOneRankResumes: rank 1 kills itself
// (SIGKILL, as a crashed or preempted node) at its 5th step, in epoch 3; rank 0 writes its error
// to PSP_DDP_OUT and exits 3.
class KillAtStep final : public SequenceSource {
 public:
  KillAtStep(const std::vector<Sequence>& d, int kill_at) : data_(d), kill_at_(kill_at) {}
  long epoch_sequences() const override { return data_.epoch_sequences(); }
  void begin_step() override {
    if (++steps_ == kill_at_) std::raise(SIGKILL);
  }
  const Sequence& pick(std::mt19937_64& rng) override { return data_.pick(rng); }

 private:
  SequencesInMemory data_;
  int steps_ = 0;
  const int kill_at_;
};

TEST(DistributedRank, DiesOrReportsThePeersDeath) {
  const char* out = std::getenv("PSP_DDP_OUT");
  const char* ckpt = std::getenv("PSP_DDP_CKPT");
  if (!out || !ckpt) GTEST_SKIP() << "a rank of DistributedJob's kill test (PSP_DDP_CKPT unset)";
  const DistributedParams dp = distributed_from_env();
  ProcessGroup g(dp);
  Rnn net(ddp_config("lstm"), 7);
  TrainParams p = ddp_params(2);
  p.epochs = 10, p.group = &g, p.checkpoint = ckpt;
  const std::vector<Sequence> data = ddp_data();  // 8 sequences: 2 steps per epoch
  KillAtStep source(data, dp.rank == 1 ? 5 : -1);
  try {
    net.train(source, p);
  } catch (const Error& e) {
    std::ofstream(out) << e.what();
    std::exit(3);
  }
}

// Issue 19's failure test: one rank dies mid-run; the other stops with a message (rather than
// hanging), the checkpoint of the last finished epoch is intact, and one rank resumes from it.
TEST(DistributedJob, AKilledRankEndsTheOtherAndOneRankResumes) {
  const std::string dir = ::testing::TempDir(), ckpt = dir + "/ddp_kill.ckpt",
                    msg = dir + "/ddp_kill_msg";
  std::remove(ckpt.c_str());
  std::remove(msg.c_str());
  const int port = 33500 + int(::getpid() % 3000);
  int rc[2] = {-1, -1};
  std::vector<std::thread> ranks;
  for (int r = 0; r < 2; ++r)
    ranks.emplace_back([&, r] {
      const std::string cmd =
          "RANK=" + std::to_string(r) +
          " WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) +
          " PSP_DDP_OUT=" + msg + " PSP_DDP_CKPT=" + ckpt + " " + PSP_NN_TESTS +
          " --gtest_filter=DistributedRank.DiesOrReportsThePeersDeath > " + dir + "/ddp_kill" +
          std::to_string(r) + ".log 2>&1";
      rc[r] = std::system(cmd.c_str());
    });
  for (auto& t : ranks) t.join();
  // rank 1: killed (the shell reports 128 + 9); rank 0: exit 3 with the message
  EXPECT_EQ(WEXITSTATUS(rc[1]), 128 + SIGKILL) << rc[1];
  ASSERT_EQ(WEXITSTATUS(rc[0]), 3) << "rank 0 did not stop with the error: " << rc[0];
  std::stringstream text;
  text << std::ifstream(msg).rdbuf();
  std::printf("[ ddp ] rank 1 killed in epoch 3; rank 0: %s\n", text.str().c_str());
  EXPECT_NE(text.str().find("rank 0: the gradient exchange failed"), std::string::npos);
  // one process resumes the 2-rank job from its checkpoint (epochs 1 and 2 done)
  Rnn resumed(ddp_config("lstm"), 99);
  TrainParams p = ddp_params(4);
  p.epochs = 4, p.checkpoint = ckpt, p.resume = true;
  const TrainSummary s = resumed.train(ddp_data(), p);
  EXPECT_EQ(s.first_epoch, 2);
  EXPECT_EQ(s.epochs_done, 4);
  EXPECT_TRUE(std::isfinite(s.last_loss));
}

TEST(Rnn, StreamingEqualsWholeSequence) {
  RnnConfig c;
  c.in = 5;
  c.out = 2;
  c.hidden = 16;
  c.layers = 2;
  Rnn net(c, 4);
  const Sequence s = toy(50, 5, 2, 2);
  const std::vector<float> whole = net.run(s.x, s.frames);
  RnnStream st;
  float y[2];
  double worst = 0;
  for (int t = 0; t < s.frames; ++t) {
    net.step(st, s.x.data() + size_t(t) * 5, y);
    for (int k = 0; k < 2; ++k)
      worst = std::max(worst, double(std::abs(y[k] - whole[size_t(t) * 2 + size_t(k)])));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(Rnn, SaveLoadGivesIdenticalOutputs) {
  RnnConfig c;
  c.in = 3;
  c.out = 3;
  c.hidden = 8;
  Rnn a(c, 5), b(c, 6);
  const Sequence s = toy(20, 3, 3, 3);
  const std::string path = ::testing::TempDir() + "/rnn.pt";
  a.save(path);
  EXPECT_NE(a.run(s.x, s.frames), b.run(s.x, s.frames));
  b.load(path);
  EXPECT_EQ(a.run(s.x, s.frames), b.run(s.x, s.frames));
  RnnConfig other = c;
  other.hidden = 9;
  Rnn wrong(other);
  EXPECT_THROW(wrong.load(path), Error);
  EXPECT_THROW(b.load("/nonexistent/rnn.pt"), Error);
}

TEST(Rnn, ResumedTrainingEqualsUninterruptedTraining) {
  RnnConfig c;
  c.in = 4;
  c.out = 2;
  c.hidden = 12;
  c.dropout = 0.1;  // the dropout masks come from torch's generator: it must be restored too
  const std::vector<Sequence> data = {toy(40, 4, 2, 0), toy(40, 4, 2, 1), toy(40, 4, 2, 2)};
  TrainParams p;
  p.epochs = 6;
  p.batch = 2;
  p.window = 30;
  p.input_noise = 0.01;
  p.lr_final = 1e-4;  // the decayed rate must be restored on resume too
  p.progress = false;
  Rnn straight(c, 7);
  straight.train(data, p);
  Rnn part(c, 7);
  p.checkpoint = ::testing::TempDir() + "/ckpt.pt";
  std::remove(p.checkpoint.c_str());
  p.stop_after = 3;
  part.train(data, p);  // stopped after 3 epochs
  Rnn resumed(c, 99);   // other initial weights: everything must come from the checkpoint
  p.stop_after = 0;
  p.resume = true;
  const TrainSummary s = resumed.train(data, p);
  EXPECT_EQ(s.first_epoch, 3);
  EXPECT_EQ(straight.run(data[0].x, 40), resumed.run(data[0].x, 40));
}

// the Eigen inference of an exported network equals LibTorch's whole-sequence output
double fast_vs_torch(const RnnConfig& c, std::uint64_t seed, bool half = false) {
  Rnn net(c, seed);
  const Sequence s = toy(40, c.in, c.out, int(seed));
  std::vector<float> init(size_t(c.out));
  for (int k = 0; k < c.out; ++k) init[size_t(k)] = 0.3f * float(k) - 0.2f;
  const std::vector<float> whole = net.run(s.x, s.frames, init.data());
  const std::string path = ::testing::TempDir() + "/fast.npz";
  net.export_npz(path);
  if (half) {
    EXPECT_GT(halve_network_file(path), 0);
    EXPECT_EQ(halve_network_file(path), 0);  // already half
  }
  const FastNet fast = load_fast_net(path);
  FastState st = make_state(fast);
  fast_reset(fast, st, init.data());
  std::vector<float> y(size_t(c.out));
  double worst = 0;
  for (int t = 0; t < s.frames; ++t) {
    fast_step(fast, st, s.x.data() + size_t(t) * size_t(c.in), y.data());
    for (int k = 0; k < c.out; ++k)
      worst = std::max(worst, double(std::abs(y[size_t(k)] - whole[size_t(t * c.out + k)])));
  }
  return worst;
}

// the block the FastNet tests vary: 7 -> 5, 2 x 24
RnnConfig small_block() {
  RnnConfig c;
  c.in = 7;
  c.out = 5;
  c.hidden = 24;
  c.layers = 2;
  return c;
}

TEST(FastNet, EqualsTorchForEveryBlock) {
  RnnConfig c = small_block();
  EXPECT_LT(fast_vs_torch(c, 1), 1e-5) << "RNN block";
  c.input_linear = false;
  c.layers = 3;
  EXPECT_LT(fast_vs_torch(c, 2), 1e-5) << "raw-input LSTM (PNP)";
  c.init = InitKind::output;
  EXPECT_LT(fast_vs_torch(c, 3), 1e-5) << "RNN with initialisation from the first output";
  c.init = InitKind::zero;
  c.input_linear = true;
  EXPECT_LT(fast_vs_torch(c, 4), 1e-5) << "RNN with the learned zero initialisation";
  c.init = InitKind::none;
  c.kind = NetKind::mlp;
  EXPECT_LT(fast_vs_torch(c, 5), 1e-5) << "MLP";
}

// psp shrink-models: float16 weights change the outputs by their rounding only (and not 0)
// fast_step_pair (the mirrored pass): two streams of one network, each what fast_step gives it,
// for every block, widths that are not multiples of the SIMD width, and different inputs
TEST(FastNet, PairedStreamsEqualSingleStreams) {
  RnnConfig c = small_block();
  c.in = 41;
  c.hidden = 21;
  std::vector<RnnConfig> blocks;
  blocks.push_back(c);  // RNN block
  c.input_linear = false;
  c.init = InitKind::output;
  blocks.push_back(c);  // raw-input LSTM initialised from the first output
  c.init = InitKind::zero;
  blocks.push_back(c);
  c.init = InitKind::none;
  c.kind = NetKind::mlp;
  blocks.push_back(c);
  for (size_t b = 0; b < blocks.size(); ++b) {
    const RnnConfig& cfg = blocks[b];
    const std::string path = ::testing::TempDir() + "/pair" + std::to_string(b) + ".npz";
    Rnn(cfg, 30 + b).export_npz(path);
    const FastNet net = load_fast_net(path);
    const Sequence u = toy(30, cfg.in, cfg.out, 1), v = toy(30, cfg.in, cfg.out, 2);
    std::vector<float> init(size_t(cfg.out), 0.1f);
    FastState s1 = make_state(net), s2 = make_state(net), p1 = make_state(net),
              p2 = make_state(net);
    for (FastState* s : {&s1, &s2, &p1, &p2}) fast_reset(net, *s, init.data());
    std::vector<float> y1(size_t(cfg.out)), y2(y1), q1(y1), q2(y1);
    double worst = 0, apart = 0;
    for (int t = 0; t < u.frames; ++t) {
      const float* xu = u.x.data() + size_t(t) * size_t(cfg.in);
      const float* xv = v.x.data() + size_t(t) * size_t(cfg.in);
      fast_step(net, s1, xu, y1.data());
      fast_step(net, s2, xv, y2.data());
      fast_step_pair(net, p1, p2, xu, xv, q1.data(), q2.data());
      for (int k = 0; k < cfg.out; ++k) {
        worst = std::max({worst, double(std::abs(q1[size_t(k)] - y1[size_t(k)])),
                          double(std::abs(q2[size_t(k)] - y2[size_t(k)]))});
        apart = std::max(apart, double(std::abs(y1[size_t(k)] - y2[size_t(k)])));
      }
    }
    EXPECT_LT(worst, 1e-5) << "block " << b;
    EXPECT_GT(apart, 1e-2) << "block " << b;  // the two streams really differ
  }
}

TEST(FastNet, HalfWeightsGiveNearlyTheSameOutputs) {
  RnnConfig c = small_block();
  const double err = fast_vs_torch(c, 1, true);
  EXPECT_LT(err, 5e-3);
  EXPECT_GT(err, 1e-7);
  c.input_linear = false;
  c.kind = NetKind::mlp;
  EXPECT_LT(fast_vs_torch(c, 5, true), 5e-3);
}

// psp train --init: a shipped network (float32, or float16 from shrink-models) is the start of a
// fine-tune; a network of other sizes is refused, naming the file
TEST(RnnImport, TakesTheExportedWeightsExactlyOrHalved) {
  RnnConfig c = small_block();
  c.init = InitKind::output;
  const Sequence s = toy(30, c.in, c.out, 7);
  std::vector<float> init(size_t(c.out), 0.1f);
  Rnn trained(c, 11);
  const std::string path = ::testing::TempDir() + "/import.npz";
  trained.export_npz(path);
  Rnn fresh(c, 12);
  const std::vector<float> want = trained.run(s.x, s.frames, init.data());
  ASSERT_NE(fresh.run(s.x, s.frames, init.data()), want);  // other seed, other weights
  fresh.import_npz(path);
  EXPECT_EQ(fresh.run(s.x, s.frames, init.data()), want);
  ASSERT_GT(halve_network_file(path), 0);
  Rnn halved(c, 13);
  halved.import_npz(path);
  const std::vector<float> got = halved.run(s.x, s.frames, init.data());
  double worst = 0;
  for (size_t k = 0; k < got.size(); ++k)
    worst = std::max(worst, double(std::abs(got[k] - want[k])));
  EXPECT_LT(worst, 5e-3);
  EXPECT_GT(worst, 0.0);
  RnnConfig other = c;
  other.hidden = 16;
  Rnn wrong(other, 1);
  try {
    wrong.import_npz(path);
    FAIL() << "a network of other sizes was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sizes"), std::string::npos) << e.what();
  }
}

TEST(FastNet, InitialisationChangesTheOutput) {
  RnnConfig c;
  c.in = 3;
  c.out = 2;
  c.hidden = 8;
  c.init = InitKind::output;
  Rnn net(c, 9);
  const Sequence s = toy(10, 3, 2, 0);
  const float a[2] = {0, 0}, b[2] = {1, -1};
  EXPECT_NE(net.run(s.x, s.frames, a), net.run(s.x, s.frames, b));
  EXPECT_THROW(net.run(s.x, s.frames), Error);  // the first output is required
}

TEST(FastNet, RejectsBadFiles) {
  EXPECT_THROW(load_fast_net("/nonexistent/net.npz"), Error);
  const std::string path = ::testing::TempDir() + "/notnet.npz";
  io::write_npz(path, {io::npy_f32("x", {1, 2}, {2})});
  try {
    load_fast_net(path);
    FAIL() << "loaded a file without a network";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("psp_net_config"), std::string::npos) << e.what();
  }
}

TEST(Rnn, ContactLossLearnsABinaryTarget) {
  RnnConfig c = small_lstm(2, 1, 16);
  Sequence s;  // target: is the first input positive?
  s.frames = 80;
  for (int t = 0; t < s.frames; ++t) {
    const float v = float(std::sin(0.3 * t));
    s.x.insert(s.x.end(), {v, 0.5f});
    s.y.push_back(v > 0 ? 1.0f : 0.0f);
  }
  Rnn net(c, 2);
  TrainParams p;
  p.epochs = 300;
  p.batch = 1;
  p.window = 80;
  p.lr = 1e-2;
  p.loss = Loss::bce;
  p.progress = false;
  const TrainSummary sum = net.train({s}, p);
  EXPECT_LT(sum.last_loss, 0.1) << sum.brief();
  const std::vector<float> y = net.run(s.x, s.frames);
  int right = 0;
  for (int t = 0; t < s.frames; ++t) right += (y[size_t(t)] > 0) == (s.y[size_t(t)] > 0.5f);
  EXPECT_GE(right, 76);
}

TEST(Rnn, AccumulatedVelocityLossAndEpochCallback) {
  RnnConfig c = small_lstm(4, 3, 16);
  const std::vector<Sequence> data = {toy(60, 4, 3, 0)};
  Rnn net(c, 3);
  TrainParams p;
  p.epochs = 200;
  p.batch = 1;
  p.window = 60;
  p.lr = 1e-2;
  p.loss = Loss::accumulated;
  p.progress = false;
  p.noise_per_input = {0, 0, 0, 0.01f};
  int calls = 0;
  p.on_epoch = [&](int epoch) {
    EXPECT_EQ(epoch, ++calls);
    return std::string();
  };
  const TrainSummary sum = net.train(data, p);
  EXPECT_EQ(calls, 200);
  EXPECT_LT(sum.last_loss, sum.first_loss / 50) << sum.brief();
  p.noise_per_input = {0.1f};  // wrong size
  EXPECT_THROW(net.train(data, p), Error);
}

// Padded windows with every clip at least a window long draw the same windows as the cropped ones,
// and their masked losses equal the plain ones: the same run, to rounding, for every loss
TEST(Rnn, PaddedWindowsEqualCroppedOnesWhenNoClipIsShort) {
  RnnConfig c = small_lstm(4, 3, 16);
  std::vector<Sequence> data;
  for (int k = 0; k < 4; ++k) data.push_back(toy(50 + 10 * k, 4, 3, k));
  for (Sequence& s : data)  // a target in [0, 1] for the cross-entropy
    for (float& v : s.y) v = v > 0 ? 1.0f : 0.0f;
  for (Loss loss : {Loss::mse, Loss::bce, Loss::accumulated}) {
    TrainSummary sum[2];
    std::vector<float> y[2];
    for (int padded = 0; padded < 2; ++padded) {
      Rnn net(c, 5);
      TrainParams p;
      p.epochs = 5, p.batch = 2, p.window = 40, p.lr = 1e-2, p.progress = false, p.threads = 1;
      p.loss = loss;
      p.padded = padded == 1;
      sum[padded] = net.train(data, p);
      y[padded] = net.run(data[0].x, data[0].frames);
    }
    EXPECT_NEAR(sum[1].first_loss, sum[0].first_loss, 1e-6 * sum[0].first_loss);
    EXPECT_NEAR(sum[1].last_loss, sum[0].last_loss, 1e-3 * sum[0].last_loss);
    EXPECT_GT(sum[0].first_loss - sum[0].last_loss, 0.05 * sum[0].first_loss);  // it trained
    for (size_t i = 0; i < y[0].size(); ++i) ASSERT_NEAR(y[1][i], y[0][i], 1e-3) << i;
  }
}

// --accumulate-to adds the n = 81, 243 sums: a larger first loss on the same windows when they are
// that long, the same loss when they are shorter
TEST(Rnn, AccumulatedLossReachesTheLongerSumsItIsGiven) {
  RnnConfig c = small_lstm(4, 3, 8);
  const std::vector<Sequence> data = {toy(100, 4, 3, 0), toy(100, 4, 3, 1)};
  auto first_loss = [&](int window, int longest) {
    Rnn net(c, 4);
    TrainParams p;
    p.epochs = 1, p.batch = 2, p.window = window, p.progress = false, p.threads = 1;
    p.loss = Loss::accumulated;
    p.padded = true;
    p.accumulate_to = longest;
    return net.train(data, p).first_loss;
  };
  EXPECT_GT(first_loss(100, 81), 1.01 * first_loss(100, 27));
  EXPECT_DOUBLE_EQ(first_loss(60, 81), first_loss(60, 27));
  TrainParams bad;
  bad.accumulate_to = 0;
  std::string why;
  EXPECT_FALSE(bad.validate(&why));
  EXPECT_NE(why.find("accumulate_to"), std::string::npos) << why;
}

// The energy term's value: 0 for a perfect prediction; for half the target in every group
// exactly the two log ratios with the 5 % floor; the warm-up frames are not read; too short a
// sequence counts nothing; bad sizes throw
TEST(Rnn, EnergyRatioErrorIsTheLogRatiosTheStatureEstimateReads) {
  const int frames = 200, out = 6, warmup = 60;
  std::vector<float> y(size_t(frames) * out), half(y.size());
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < out; ++k) {  // equal energy per group
      const size_t i = size_t(t) * out + size_t(k);
      y[i] = float(std::sin(0.07 * t + 1.3 * (k % 3)));
      half[i] = 0.5f * y[i];
    }
  EXPECT_NEAR(energy_ratio_error(y, y, frames, out, warmup), 0.0, 1e-10);
  const double e1 = 0.5 * std::log((0.25 + 0.05) / 1.05), e2 = std::log((0.5 + 0.05) / 1.05);
  EXPECT_NEAR(energy_ratio_error(half, y, frames, out, warmup), e1 * e1 + e2 * e2, 1e-5);
  std::vector<float> wild = half;
  for (size_t i = 0; i < size_t(warmup) * out; ++i) wild[i] = 100.0f;  // inside the warm-up
  EXPECT_NEAR(energy_ratio_error(wild, y, frames, out, warmup), e1 * e1 + e2 * e2, 1e-5);
  EXPECT_GT(energy_ratio_error(wild, y, frames, out, 0), 1.0);
  const size_t short_n = size_t(warmup + 59) * out;  // under a second beyond the warm-up
  EXPECT_EQ(energy_ratio_error({half.begin(), half.begin() + long(short_n)},
                               {y.begin(), y.begin() + long(short_n)}, warmup + 59, out, warmup),
            0.0);
  EXPECT_THROW(energy_ratio_error(half, y, frames, 4, warmup), Error);
  EXPECT_THROW(energy_ratio_error(half, y, frames + 1, out, warmup), Error);
}

// With a band filter the energies are those of the filtered signals: a 5 Hz disturbance on the
// prediction counts unfiltered and hardly through 0.3-1 Hz; a unit impulse is no filter
TEST(Rnn, EnergyRatioErrorThroughABandFilterIgnoresWhatTheBandRemoves) {
  const int frames = 600, out = 3;
  std::vector<float> y, noisy;
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < out; ++k) {
      y.push_back(float(std::sin(2 * M_PI * 0.6 * t / 60 + k)));
      noisy.push_back(y.back() + float(std::sin(2 * M_PI * 5.0 * t / 60)));
    }
  const BandPass q = band_pass(0.3, 1.0, 60);
  const std::vector<float> band = band_pass_impulse(q, 360);
  BandPassState st;  // the FIR is the streamed filter (to its 6 s of memory)
  for (int t = 0; t < 300; ++t) {
    double fir = 0;
    for (int k = 0; k <= t; ++k) fir += double(band[size_t(k)]) * noisy[size_t(t - k) * out];
    ASSERT_NEAR(fir, band_step(q, st, noisy[size_t(t) * out]), 1e-5) << t;
  }
  EXPECT_GT(energy_ratio_error(noisy, y, frames, out), 0.05);
  EXPECT_LT(energy_ratio_error(noisy, y, frames, out, 60, band), 0.002);
  EXPECT_NEAR(energy_ratio_error(noisy, y, frames, out, 60, {1.0f}),
              energy_ratio_error(noisy, y, frames, out), 1e-9);
}

// energy_block sums frames first: a prediction that jitters +-1 about nothing has the per-frame
// energy of a steady unit velocity but none of its displacement (the shrunk path of a velocity
// network), which only the 60-frame sums see
TEST(Rnn, EnergyRatioErrorOnBlockSumsSeesAPathThatGoesNowhere) {
  const int frames = 300, out = 3;
  std::vector<float> y, jitter;
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < out; ++k) {
      y.push_back(k == 0 ? 1.0f : 0.0f);
      jitter.push_back(k == 0 ? (t % 2 ? 1.0f : -1.0f) : 0.0f);
    }
  const double corr = std::log((0.1 + 0.05) / 1.05);  // the cross energy at its bound
  EXPECT_NEAR(energy_ratio_error(jitter, y, frames, out, 60), corr * corr, 1e-5);
  const double e1 = 0.5 * std::log(0.05 / 1.05);  // sums of 60: no energy, no cross energy
  EXPECT_NEAR(energy_ratio_error(jitter, y, frames, out, 60, {}, 60), 5 * e1 * e1, 1e-4);
  EXPECT_NEAR(energy_ratio_error(y, y, frames, out, 60, {}, 60), 0.0, 1e-10);
  const std::vector<float> j110(jitter.begin(), jitter.begin() + 110 * out),
      y110(y.begin(), y.begin() + 110 * out);
  EXPECT_EQ(energy_ratio_error(j110, y110, 110, out, 60, {}, 60), 0.0);  // no whole second left
}

// A target whose phase the input cannot tell: the MSE's best guess is a small output (the
// shrinkage that biases the stature estimate); the energy term makes the network keep the
// target's energy. It also enters the first loss, and needs padded windows.
TEST(Rnn, EnergyWeightTeachesTheTargetsEnergy) {
  RnnConfig c = small_lstm(1, 3, 16);
  std::vector<Sequence> data;
  for (int k = 0; k < 8; ++k) {
    Sequence s;
    s.frames = 160;
    for (int t = 0; t < s.frames; ++t) {
      s.x.push_back(float(std::sin(0.1 * t)));  // the same for every clip
      for (int j = 0; j < 3; ++j) s.y.push_back(float(std::sin(0.1 * t + 0.8 * k + j)));
    }
    data.push_back(s);
  }
  double error[2], first[2];
  for (int with = 0; with < 2; ++with) {
    Rnn net(c, 3);
    TrainParams p;
    p.epochs = 60, p.batch = 4, p.window = 160, p.lr = 1e-2, p.progress = false, p.threads = 1;
    p.padded = true;
    p.energy_weight = with ? 1.0 : 0.0;
    p.energy_warmup = 20;
    first[with] = net.train(data, p).first_loss;
    error[with] = 0;
    for (const Sequence& s : data)
      error[with] += energy_ratio_error(net.run(s.x, s.frames), s.y, s.frames, 3, 20) / 8;
  }
  EXPECT_GT(first[1], first[0] * 1.01);
  EXPECT_LT(error[1], 0.5 * error[0]) << error[0] << " " << error[1];
  TrainParams bad;
  bad.energy_weight = 1;  // without padded windows
  std::string why;
  EXPECT_FALSE(bad.validate(&why));
  EXPECT_NE(why.find("energy_weight"), std::string::npos) << why;
}

// A clock: zero input, target t / 40 from the clip's first frame. Half the clips are 10 frames:
// cropped windows never go past frame 10, so the clock stops there; padded windows of 40 learn it
// to the end, and their padding (zero input, zero target, like a real frame of a short clip) must
// stay out of the loss or it would drag the late frames towards zero.
TEST(Rnn, PaddedWindowsTeachFramesBeyondTheShortestClip) {
  RnnConfig c = small_lstm(1, 1, 16);
  auto clock = [](int frames) {
    Sequence s;
    s.frames = frames;
    s.x.assign(size_t(frames), 0.0f);
    for (int t = 0; t < frames; ++t) s.y.push_back(float(t) / 40);
    return s;
  };
  const std::vector<Sequence> data = {clock(10), clock(40)};
  double late_error[2] = {0, 0};  // mean |error| over frames 20..39
  for (int padded = 0; padded < 2; ++padded) {
    Rnn net(c, 7);
    TrainParams p;
    p.epochs = 400, p.batch = 2, p.window = 40, p.lr = 1e-2, p.progress = false, p.threads = 1;
    p.padded = padded == 1;
    net.train(data, p);
    const std::vector<float> y = net.run(data[1].x, 40);
    for (int t = 20; t < 40; ++t)
      late_error[padded] += std::abs(y[size_t(t)] - data[1].y[size_t(t)]) / 20;
  }
  EXPECT_LT(late_error[1], 0.1);  // unmasked padding: 0.35; cropped: 0.44
  EXPECT_GT(late_error[0], 3 * late_error[1]);
}

// an untrained estimator of `kind` (LSTMs of 2 x hidden), exported into a folder of its own
// (TAG_KIND) and loaded
EstimatorModel untrained_estimator(const char* kind, const std::string& tag, int hidden, int seed) {
  const std::string dir = ::testing::TempDir() + "/" + tag + "_" + kind;
  std::filesystem::create_directories(dir);
  for (SubNet n : subnets_of(kind)) {
    SubNetSpec spec = subnet_spec(n);
    spec.config.hidden = hidden;
    if (spec.config.kind == NetKind::lstm) spec.config.layers = 2;
    Rnn(spec.config, seed).export_npz(dir + "/" + spec.name + ".npz");
  }
  return load_estimator(dir, estimator_kind(kind));
}

// frame t of a slow turn of every sensor, each its own way
void estimator_test_frame(int t, ImuFrame& f) {
  for (int i = 0; i < kImus; ++i) {
    f.R_mb[size_t(i)] = so3_exp(Vec3(0.01 * t, 0.3 * i, 0.1));
    f.acc_m[size_t(i)] = Vec3(std::sin(0.1 * t), 0.5, i);
    f.gyro_m[size_t(i)] = Vec3(0.1, 0.2, 0.3);
  }
}

// untrained estimators of both kinds, exported and streamed: finite, proper rotations, the measured
// root orientation, no allocation per frame, and a NaN frame held and counted
TEST(Estimator, StreamsBothKindsWithoutAllocatingOrNaN) {
  for (const char* kind : {"pip", "pnp"}) {
    const EstimatorModel m = untrained_estimator(kind, "est", 16, 3);
    EstimatorState st = make_state(m);
    EstimatorOutput out;
    ImuFrame f;
    long allocs = 0;
    for (int t = 0; t < 50; ++t) {
      estimator_test_frame(t, f);
      if (t == 30) f.acc_m[2].x() = std::nan("");
      g_allocs = 0;
      g_count_allocs = true;
      estimator_step(m, st, f, out);
      g_count_allocs = false;
      allocs += g_allocs;
      for (int j = 0; j < 24; ++j) {
        ASSERT_TRUE(out.R_local[size_t(j)].allFinite()) << kind << " frame " << t;
        EXPECT_NEAR(out.R_local[size_t(j)].determinant(), 1.0, 1e-4);
        ASSERT_TRUE(out.vel_w[size_t(j)].allFinite());
      }
      if (t != 30) EXPECT_LT((out.R_local[0] - f.R_mb[kRootImu]).norm(), 1e-9);
    }
    EXPECT_EQ(allocs, 0) << kind;
    EXPECT_EQ(st.nonfinite, 1) << kind;
  }
  EXPECT_THROW(load_estimator("/nonexistent", EstimatorKind::pnp), Error);
}

// estimator_step_pair: two streams, each what estimator_step gives it (a NaN frame in one of
// them held and counted in that one only), without allocating
TEST(Estimator, PairedStreamsEqualSingleStreams) {
  for (const char* kind : {"pip", "pnp"}) {
    const EstimatorModel m = untrained_estimator(kind, "est_pair", 20, 9);
    EstimatorState a = make_state(m), b = make_state(m), pa = make_state(m), pb = make_state(m);
    EstimatorOutput oa, ob, qa, qb;
    ImuFrame f, g;
    double worst = 0;
    long allocs = 0;
    for (int t = 0; t < 40; ++t) {
      estimator_test_frame(t, f);
      for (int i = 0; i < kImus; ++i) {
        g.R_mb[size_t(i)] = so3_exp(Vec3(-0.02 * t, 0.1 * i, 0.4));
        g.acc_m[size_t(i)] = Vec3(0.3, std::cos(0.2 * t), -i);
        g.gyro_m[size_t(i)] = Vec3(-0.3, 0.1, 0.0);
      }
      if (t == 25) g.acc_m[1].x() = std::nan("");
      estimator_step(m, a, f, oa);
      estimator_step(m, b, g, ob);
      g_allocs = 0;
      g_count_allocs = true;
      estimator_step_pair(m, pa, pb, f, g, qa, qb);
      g_count_allocs = false;
      allocs += g_allocs;
      for (int j = 0; j < body::kNumJoints; ++j) {
        worst = std::max({worst, (qa.R_local[size_t(j)] - oa.R_local[size_t(j)]).norm(),
                          (qb.R_local[size_t(j)] - ob.R_local[size_t(j)]).norm(),
                          (qa.vel_w[size_t(j)] - oa.vel_w[size_t(j)]).norm(),
                          (qb.vel_w[size_t(j)] - ob.vel_w[size_t(j)]).norm(),
                          (qb.joints_r[size_t(j)] - ob.joints_r[size_t(j)]).norm()});
      }
      worst = std::max({worst, std::abs(qa.contact[0] - oa.contact[0]),
                        std::abs(qb.contact[1] - ob.contact[1])});
    }
    EXPECT_LT(worst, 1e-4) << kind;
    EXPECT_GT((oa.R_local[4] - ob.R_local[4]).norm(), 1e-3) << kind;  // the streams differ
    EXPECT_EQ(allocs, 0) << kind;
    EXPECT_EQ(pa.nonfinite, 0) << kind;
    EXPECT_EQ(pb.nonfinite, b.nonfinite) << kind;
    EXPECT_EQ(pb.nonfinite, 1) << kind;
  }
}

// a full model set of small untrained networks (sizes matter here, not values), in a folder of
// the calling test's own: ctest runs tests as parallel processes sharing the temp folder
std::string untrained_models() {
  const std::string dir = ::testing::TempDir() + "/tracker_models_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(dir);
  for (const char* e : {"pip", "pnp", "ra", "rv"})
    for (SubNet n : subnets_of(e)) {
      SubNetSpec spec = subnet_spec(n);
      spec.config.hidden = 16;
      if (spec.config.kind == NetKind::lstm) spec.config.layers = 1;
      Rnn(spec.config, 5).export_npz(dir + "/" + spec.name + ".npz");
    }
  return dir;
}

// every method of the tracker on untrained networks: runs, never NaN, the root stays finite
// through a NaN sample, and a child body gets its own physics model only under psp
TEST(Tracker, EveryMethodStreamsFinitePoses) {
  const std::string dir = untrained_models();
  body::BodySpec child;
  child.height_m = 1.1;
  const body::UserBody body = body::make_body(child);
  EXPECT_NEAR(body.shape.height, 1.1, 1e-6);
  for (const char* method : {"pip", "pnp", "pnp+r", "psp"})
    for (bool physics : {true, false}) {
      pipeline::TrackerParams p;
      p.method = pipeline::parse_method(method);
      p.physics = physics;
      const pipeline::TrackerModel m(dir, body, p);
      if (physics)
        EXPECT_NEAR(m.physics()->shape().height,
                    p.method == pipeline::Method::psp ? 1.1 : body::template_body().height, 1e-6);
      pipeline::TrackerState s = pipeline::make_state(m);
      pipeline::TrackerOutput out;
      ImuFrame f;
      for (int t = 0; t < 40; ++t) {
        for (int i = 0; i < kImus; ++i) {
          f.R_mb[size_t(i)] = so3_exp(Vec3(0.02 * t, 0.1 * i, 0));
          f.acc_m[size_t(i)] = Vec3(0.3 * std::sin(0.2 * t), 0.1, 0);
          f.gyro_m[size_t(i)] = Vec3(0, 0.1, 0);
        }
        if (t == 20) f.acc_m[0].y() = std::nan("");
        pipeline::tracker_step(m, s, f, out);
        ASSERT_TRUE(out.root_w.allFinite()) << method << " " << physics << " frame " << t;
        for (const Mat3& R : out.R_local) ASSERT_TRUE(R.allFinite());
      }
      EXPECT_EQ(s.est.nonfinite, 1) << method;
    }
  EXPECT_THROW(pipeline::parse_method("psp2"), Error);
  body::BodySpec bad;
  bad.height_m = 4;
  EXPECT_THROW(body::make_body(bad), Error);
}

// three short random clips on sampled bodies, as psp synth writes them, and untrained networks
struct ScoringSet {
  std::string models = untrained_models();
  std::vector<synth::SynthClip> clips;
  std::vector<body::BodySpec> bodies;
  ScoringSet() {
    std::mt19937 rng(21);
    for (int k = 0; k < 3; ++k) {
      const body::Motion gt = test::random_motion(rng, 50, 60, body::template_body(), 0.3);
      const synth::SampledBody b = synth::sample_body({}, 7, k);
      const std::string path = ::testing::TempDir() + "/clip" + std::to_string(k) + ".npz";
      io::write_npz(path, synth::make_sequence(gt, b, {}, nullptr));
      clips.push_back(synth::load_synth_clip(path));
      body::BodySpec spec;
      spec.height_m = b.shape.height;
      bodies.push_back(spec);
    }
  }
  eval::TrackScore score(const pipeline::TrackerParams& p, const eval::ScoreOptions& o) const {
    return eval::score_tracker(models, p, clips, bodies, o);
  }
};

// scoring over clips: the same numbers on 1 and 2 threads, finite, one entry per clip
TEST(Tracker, ScoringDoesNotDependOnThreads) {
  const ScoringSet set;
  const pipeline::TrackerParams p;
  const eval::TrackScore one = set.score(p, {false, 1});
  const eval::TrackScore two = set.score(p, {false, 2});
  ASSERT_EQ(one.per_sequence.size(), 3u);
  ASSERT_EQ(one.per_sequence_translation.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(one.per_sequence[i].joint_cm, two.per_sequence[i].joint_cm);
    EXPECT_EQ(one.per_sequence_translation[i].per_metre, two.per_sequence_translation[i].per_metre);
  }
  EXPECT_EQ(eval::mean_translation(one.per_sequence_translation).per_metre,
            one.translation.per_metre);  // the total is the clips' mean
  EXPECT_TRUE(std::isfinite(one.pose.sip_deg));
  EXPECT_EQ(one.pose.frames, 150);
}

// psp eval --roots: the kept roots are the ones scored, one per frame; none unless asked
TEST(Tracker, KeptRootsAreTheScoredOnes) {
  const ScoringSet set;
  const pipeline::TrackerParams p;
  eval::ScoreOptions o{false, 1};
  EXPECT_TRUE(set.score(p, o).per_sequence_root_w.empty());
  o.keep_roots = true;
  const eval::TrackScore s = set.score(p, o);
  ASSERT_EQ(s.per_sequence_root_w.size(), set.clips.size());
  for (size_t i = 0; i < set.clips.size(); ++i) {
    const std::vector<Vec3>& root = s.per_sequence_root_w[i];
    ASSERT_EQ(root.size(), size_t(set.clips[i].frames));
    for (const Vec3& r : root) ASSERT_TRUE(r.allFinite());
    EXPECT_EQ(eval::translation_errors(root, set.clips[i].tgt_trans).per_metre,
              s.per_sequence_translation[i].per_metre);
  }
}

// psp eval --oracle: the true pose through an untrained estimator is the truth exactly without
// physics, and physics on the true pose, velocities and contacts is far better than on the
// untrained networks' output
TEST(Tracker, TheOracleGivesTheNamedStagesTheTruth) {
  const ScoringSet set;
  pipeline::TrackerParams p;
  eval::ScoreOptions o{false, 1};
  const eval::TrackScore own = set.score(p, o);
  o.oracle = eval::parse_oracle("pose,velocity,contact");
  const eval::TrackScore told = set.score(p, o);
  EXPECT_LT(told.pose.sip_deg, 0.5 * own.pose.sip_deg);
  EXPECT_LT(told.pose.joint_cm, 0.5 * own.pose.joint_cm);
  p.physics = false;
  o.oracle = eval::parse_oracle("pose");
  const eval::TrackScore exact = set.score(p, o);
  EXPECT_NEAR(exact.pose.sip_deg, 0, 1e-6);
  EXPECT_NEAR(exact.pose.joint_cm, 0, 1e-6);
  EXPECT_FALSE(eval::parse_oracle("").any());
  EXPECT_TRUE(eval::parse_oracle("contact").contact);
  EXPECT_TRUE(eval::parse_oracle("acc").acc);
  EXPECT_THROW(eval::parse_oracle("pose,speed"), Error);
}

// psp's own physics gains; the baselines keep the published ones; given parameters are used as is
TEST(Tracker, EachMethodHasItsPhysicsParameters) {
  const physics::OptimizerParams published;
  EXPECT_EQ(pipeline::optimizer_params(pipeline::Method::pnp).kp_angular, published.kp_angular);
  EXPECT_EQ(pipeline::optimizer_params(pipeline::Method::pip).kd_angular, published.kd_angular);
  const physics::OptimizerParams ours = pipeline::optimizer_params(pipeline::Method::psp);
  EXPECT_GT(ours.kp_angular, published.kp_angular);
  const std::string dir = untrained_models();
  const body::UserBody body = body::make_body({});
  pipeline::TrackerParams p;
  p.method = pipeline::Method::psp;
  EXPECT_EQ(pipeline::TrackerModel(dir, body, p).optimizer().kp_angular, ours.kp_angular);
  p.optimizer = published;
  EXPECT_EQ(pipeline::TrackerModel(dir, body, p).optimizer().kp_angular, published.kp_angular);
  p.optimizer->mu = -1;
  EXPECT_THROW(pipeline::TrackerModel(dir, body, p), Error);
}

// --oracle acc: the estimator reads the template's accelerations in place of R_a's output
TEST(Tracker, TheAccelerationOracleReplacesRetargeting) {
  body::BodySpec child;
  child.height_m = 1.1;
  pipeline::TrackerParams p;
  p.method = pipeline::Method::psp;
  const pipeline::TrackerModel m(untrained_models(), body::make_body(child), p);
  pipeline::TrackerState s = pipeline::make_state(m), own = pipeline::make_state(m);
  pipeline::TrackerOutput out;
  ImuFrame f;
  std::array<Vec3, kImus> tmpl;
  for (int i = 0; i < kImus; ++i) {
    f.R_mb[size_t(i)] = so3_exp(Vec3(0.1, 0.2 * i, 0));
    f.acc_m[size_t(i)] = Vec3(0.5, 9.8, 0.1 * i);
    f.gyro_m[size_t(i)] = Vec3(0, 0.3, 0);
    tmpl[size_t(i)] = Vec3(1.0 + i, 9.0, -0.5);
  }
  pipeline::TrackerOracle truth;
  truth.acc_m = &tmpl;
  pipeline::tracker_step(m, s, f, out, &truth);
  pipeline::tracker_step(m, own, f, out);
  for (int i = 0; i < kImus; ++i) {
    EXPECT_EQ(s.frame.acc_m[size_t(i)], tmpl[size_t(i)]) << i;
    EXPECT_GT((own.frame.acc_m[size_t(i)] - tmpl[size_t(i)]).norm(), 0.1) << i;  // R_a's own
  }
}

// TrackerParams::mirror_average: the tracker then answers the mirror image of a stream with the
// mirror image of its pose and contacts (exactly: both streams run, their roles swapped), which
// the networks alone do not; the velocities stay the direct stream's. The body's bones made
// symmetric, as the mirrored stream needs. On by default for psp only.
TEST(Tracker, MirrorAveragingAnswersTheMirroredStreamWithTheMirroredPose) {
  const std::string dir = untrained_models();
  body::UserBody body = body::make_body({});
  const std::array<float, body::kNumBones> mirrored = pipeline::mirror_bones(body.b);
  for (int k = 0; k < body::kNumBones; ++k)
    body.b[size_t(k)] = std::max(body.b[size_t(k)], mirrored[size_t(k)]);
  ASSERT_EQ(pipeline::mirror_bones(body.b), body.b);
  const Mat3 S = Vec3(-1, 1, 1).asDiagonal();
  pipeline::TrackerParams p;
  p.method = pipeline::Method::psp;
  p.physics = false;
  p.standing_prior = false;
  EXPECT_TRUE(pipeline::TrackerModel(dir, body, p).mirrors());
  p.mirror_average = false;
  const pipeline::TrackerModel direct(dir, body, p);
  EXPECT_FALSE(direct.mirrors());
  for (bool average : {true, false}) {
    p.mirror_average = average;
    const pipeline::TrackerModel m(dir, body, p);
    pipeline::TrackerState a = pipeline::make_state(m), b = pipeline::make_state(m),
                           d = pipeline::make_state(direct);
    EXPECT_EQ(a.mirror != nullptr, average);
    pipeline::TrackerOutput oa, ob, od;
    ImuFrame f, g;
    double worst = 0;
    for (int t = 0; t < 30; ++t) {
      for (int i = 0; i < kImus; ++i) {  // every sensor on its own, asymmetric path
        f.R_mb[size_t(i)] = so3_exp(Vec3(0.03 * t, 0.1 * i + 0.02 * t, 0.05 * i));
        f.acc_m[size_t(i)] = Vec3(0.4 * std::sin(0.2 * t + i), 0.1 * i, 0.2);
        f.gyro_m[size_t(i)] = Vec3(0.1 * i, 0.3, -0.2);
      }
      pipeline::mirror_frame(f, g);
      pipeline::tracker_step(m, a, f, oa);
      pipeline::tracker_step(m, b, g, ob);
      pipeline::tracker_step(direct, d, f, od);
      for (int j = 0; j < body::kNumJoints; ++j) {
        const int k = body::mirror_joint(j);
        worst = std::max(worst, (ob.R_local[size_t(j)] - S * oa.R_local[size_t(k)] * S).norm());
        // the direct stream's velocities (paired with the mirrored one: the summation order
        // differs, nothing else)
        ASSERT_LT((oa.vel_w[size_t(j)] - od.vel_w[size_t(j)]).norm(), 1e-4) << t << " " << j;
      }
      worst = std::max(worst, std::abs(ob.contact[0] - oa.contact[1]));
      for (const Mat3& R : oa.R_local)
        ASSERT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-9);
    }
    if (average)
      EXPECT_LT(worst, 1e-9);
    else
      EXPECT_GT(worst, 1e-3);  // untrained networks are not mirror-symmetric on their own
  }
  for (pipeline::Method baseline : {pipeline::Method::pip, pipeline::Method::pnp}) {
    pipeline::TrackerParams q;
    q.method = baseline;
    EXPECT_FALSE(pipeline::TrackerModel(dir, body, q).mirrors());
  }
}

// small untrained networks of these kinds in `dir`: estimates far off the truth
void write_small_untrained(const std::string& dir, const std::vector<SubNet>& nets, int seed) {
  for (SubNet n : nets) {
    SubNetSpec spec = subnet_spec(n);
    spec.config.hidden = 16;
    if (spec.config.kind == NetKind::lstm) spec.config.layers = 1;
    Rnn(spec.config, seed).export_npz(dir + "/" + spec.name + ".npz");
  }
}

// a template clip of legs and arms swinging at 0.8 Hz while the root walks forward at 0.4 m/s
synth::SynthClip swaying_walk_clip(int frames, const std::string& name) {
  body::Motion m;
  m.fps = 60;
  m.resize(frames);
  for (int t = 0; t < frames; ++t) {
    const double s = std::sin(2 * M_PI * 0.8 * t / 60.0);
    for (int j : {1, 2, 4, 5, 16, 17}) m.frame(t)[size_t(j)] = axis_rotation(0, 0.4 * s);
    m.root_w[size_t(t)] = Vec3(0, 1.0, 0.4 * t / 60.0);
  }
  return test::template_clip(m, name);
}

// psp train --upstream: the velocity and contact networks read truth + K (estimate - truth), the
// estimate being the joint positions of the pose the estimator predicts from the clip's inputs
TEST(UpstreamEstimates, VelocityAndContactReadTheEstimatorsOwnPose) {
  const std::string dir = ::testing::TempDir() + "/upstream_models";
  std::filesystem::create_directories(dir);
  write_small_untrained(dir, subnets_of("pnp"), 7);
  const EstimatorModel est = load_estimator(dir, EstimatorKind::pnp);
  const synth::SynthClip clip = swaying_walk_clip(120, "upstream");
  const auto up = train::upstream_joints(est, clip, clip.tgt_imu);
  ASSERT_EQ(up.size(), size_t(clip.frames));
  double off = 0;
  for (int t = 0; t < clip.frames; ++t)
    for (int k = 0; k < 69; ++k) {
      ASSERT_TRUE(std::isfinite(up[size_t(t)][size_t(k)]));
      off += std::abs(up[size_t(t)][size_t(k)] -
                      clip.tmpl_joints_r[size_t(t)][size_t(k / 3 + 1)][k % 3]);
    }
  EXPECT_GT(off / (69.0 * clip.frames), 0.01);  // an untrained estimate: cm away from the truth
  // its first frame's pose is the estimator's from the clip's first true pose, as in psp eval
  EstimatorState st = make_state(est);
  estimator_reset(est, st, clip.R_local[0].data());
  EstimatorOutput out;
  estimator_step(est, st, clip.tgt_imu[0], out);
  out.R_local[0] = Mat3::Identity();
  body::FkFrame fk;
  body::forward_kinematics(est.body, out.R_local.data(), Vec3::Zero(), fk);
  EXPECT_NEAR(up[0][3 * 14 + 1], fk.p_wj[15].y(), 1e-6);  // joint 15 (head), y
  train::SequenceOptions o;
  o.upstream = &est;
  constexpr int kJ69 = 75;  // a_sta 18, R_sta 54, w_rr 3, then the 69 joint coordinates
  for (SubNet n : {SubNet::pnp_vel, SubNet::pnp_contact}) {
    const Sequence truth = train::make_sequence(n, clip);
    const int in = subnet_spec(n).config.in;
    for (double gain : {0.0, 1.0, 2.0}) {
      o.upstream_gain = gain;
      const Sequence s = train::make_sequence(n, clip, o);
      EXPECT_EQ(s.y, truth.y);  // the targets stay the truth
      for (int t : {0, 50, 119})
        for (int k = 0; k < in; ++k) {
          const size_t i = size_t(t * in + k);
          const float tr = truth.x[i];
          const float want =
              k < kJ69 ? tr : float(tr + gain * (up[size_t(t)][size_t(k - kJ69)] - tr));
          ASSERT_NEAR(s.x[i], want, 1e-5)
              << "net " << int(n) << " gain " << gain << " t " << t << " k " << k;
        }
    }
  }
  o.upstream_gain = 1;  // the pose networks read what they always read
  EXPECT_EQ(train::make_sequence(SubNet::pnp_rot, clip, o).x,
            train::make_sequence(SubNet::pnp_rot, clip).x);
  EstimatorModel pip = est;  // only a PNP-style estimator gives what these networks read
  pip.kind = EstimatorKind::pip;
  EXPECT_THROW(train::upstream_joints(pip, clip, clip.tgt_imu), Error);
  const std::vector<ImuFrame> short_in(clip.tgt_imu.begin(), clip.tgt_imu.end() - 1);
  EXPECT_THROW(train::upstream_joints(est, clip, short_in), Error);
}

// psp train --net rv --upstream: R_v reads truth + K (estimate - truth), the estimate being the
// template velocities the pnp+r chain (R_a, then the estimator) predicts from the clip's signals,
// exactly what the tracker feeds R_v at run time
TEST(UpstreamEstimates, RvReadsTheTrackersOwnVelocityEstimates) {
  const std::string dir = ::testing::TempDir() + "/upstream_rv_models";
  std::filesystem::create_directories(dir);
  std::vector<SubNet> nets = subnets_of("pnp");
  nets.push_back(SubNet::ra);
  nets.push_back(SubNet::rv);
  write_small_untrained(dir, nets, 11);
  const synth::SynthClip clip = swaying_walk_clip(90, "upstream_rv");
  const auto chain = pipeline::load_networks(dir, pipeline::Method::pnp_r);
  const auto up = train::upstream_rv_inputs(chain, clip, clip.tgt_imu);
  ASSERT_EQ(up.size(), size_t(clip.frames));
  // the tracker's own R_v input, frame by frame (pnp+r, no physics, from the first true pose)
  const body::UserBody u = train::retarget_body(clip);
  EXPECT_EQ(u.b, clip.tgt_b);  // what R_a and R_v read of the body
  EXPECT_NEAR(u.shape.height, clip.tgt_height, 1e-9);
  pipeline::TrackerParams p;
  p.method = pipeline::Method::pnp_r;
  p.physics = false;
  const pipeline::TrackerModel tm(chain, u, p);
  pipeline::TrackerState ts = pipeline::make_state(tm);
  pipeline::tracker_reset(tm, ts, clip.R_local[0].data());
  pipeline::TrackerOutput out;
  double off = 0;
  for (int t = 0; t < clip.frames; ++t) {
    pipeline::tracker_step(tm, ts, clip.tgt_imu[size_t(t)], out);
    for (int k = 0; k < 72; ++k) {
      ASSERT_TRUE(std::isfinite(up[size_t(t)][size_t(k)]));
      ASSERT_FLOAT_EQ(up[size_t(t)][size_t(k)], ts.rv_in[size_t(k)]) << "t " << t << " k " << k;
      off += std::abs(up[size_t(t)][size_t(k)] -
                      float(clip.tmpl_vel_r[size_t(t)][size_t(k / 3)][k % 3]) / kRvVelScale);
    }
  }
  EXPECT_GT(off / (72.0 * clip.frames), 0.01);  // an untrained estimate: far from the truth
  train::SequenceOptions o;
  o.upstream_rv = chain;
  const Sequence truth = train::make_sequence(SubNet::rv, clip);
  const int in = subnet_spec(SubNet::rv).config.in;
  for (double gain : {0.0, 1.0, 2.0}) {
    o.upstream_gain = gain;
    const Sequence s = train::make_sequence(SubNet::rv, clip, o);
    EXPECT_EQ(s.y, truth.y);  // the targets stay the truth
    for (int t : {0, 40, 89})
      for (int k = 0; k < in; ++k) {  // the velocities blended, the bone lengths as they were
        const size_t i = size_t(t * in + k);
        const float tr = truth.x[i];
        const float want = k < 72 ? float(tr + gain * (up[size_t(t)][size_t(k)] - tr)) : tr;
        ASSERT_NEAR(s.x[i], want, 1e-5) << "gain " << gain << " t " << t << " k " << k;
      }
  }
  EXPECT_EQ(train::make_sequence(SubNet::ra, clip, o).x, train::make_sequence(SubNet::ra, clip).x);
  const auto pnp_only = pipeline::load_networks(dir, pipeline::Method::pnp);
  EXPECT_THROW(train::upstream_rv_inputs(pnp_only, clip, clip.tgt_imu), Error);
  const std::vector<ImuFrame> short_in(clip.tgt_imu.begin(), clip.tgt_imu.end() - 1);
  EXPECT_THROW(train::upstream_rv_inputs(chain, clip, short_in), Error);
}

}  // namespace
}  // namespace psp::nn
