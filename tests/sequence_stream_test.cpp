// Training data streamed from files (issue 19), with a trainer: a shard that fits trains exactly
// like in-memory data; a streamed one deterministically (a resumed run equals an uninterrupted
// one), with flat memory however much it streams. The reader alone: sequence_reader_test.cpp.
#include "nn/sequence_stream.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include "core/error.h"
#include "toy_sequences.h"

namespace psp::nn {
namespace {

using namespace toy;

RnnConfig config() {
  RnnConfig c;
  c.in = kIn, c.out = kOut, c.hidden = 12, c.layers = 1, c.dropout = 0.1;
  return c;
}
TrainParams params() {
  TrainParams p;
  p.epochs = 4, p.batch = 2, p.window = 30, p.lr = 1e-2, p.progress = false, p.threads = 1;
  return p;
}
StreamParams stream_params(double memory_mb) {
  StreamParams s;
  s.memory_mb = memory_mb;
  s.admit_per_step = params().batch;
  s.read_ahead = 3;
  return s;
}

TEST(SequenceStream, AShardThatFitsTrainsExactlyLikeInMemoryData) {
  std::vector<Sequence> data;
  for (int k = 0; k < 12; ++k) data.push_back(load_toy("f" + std::to_string(k)));
  Rnn in_memory(config(), 5), streamed(config(), 5);
  in_memory.train(data, params());
  SequenceStream stream(files(12, true), load_toy, stream_params(100));
  streamed.train(stream, params());
  EXPECT_TRUE(stream.stats().resident);
  EXPECT_EQ(stream.stats().reads, 12);  // read once for all epochs
  EXPECT_EQ(in_memory.run(data[0].x, data[0].frames), streamed.run(data[0].x, data[0].frames));
}

TEST(SequenceStream, ResumedStreamedTrainingEqualsUninterruptedOnAnyReaderTiming) {
  const double budget = 6 * 45 * (kIn + kOut) * 4 / 1e6;
  auto run = [&](int threads, int stop_after, bool resume, const std::string& ckpt,
                 std::uint64_t seed) {
    StreamParams sp = stream_params(budget);
    sp.threads = threads;
    SequenceStream stream(files(20, true), load_toy, sp);
    TrainParams p = params();
    p.checkpoint = ckpt, p.stop_after = stop_after, p.resume = resume;
    auto net = std::make_unique<Rnn>(config(), seed);
    net->train(stream, p);
    EXPECT_FALSE(stream.stats().resident);
    return net;
  };
  const Sequence probe = load_toy("f3");
  const auto straight = run(1, 0, false, "", 5);
  const auto threaded = run(3, 0, false, "", 5);
  EXPECT_EQ(straight->run(probe.x, probe.frames), threaded->run(probe.x, probe.frames));
  const std::string ckpt = ::testing::TempDir() + "/stream_ckpt.pt";
  std::remove(ckpt.c_str());
  run(2, 2, false, ckpt, 5);                       // 2 of 4 epochs
  const auto resumed = run(2, 0, true, ckpt, 99);  // the rest, weights from the checkpoint
  EXPECT_EQ(straight->run(probe.x, probe.frames), resumed->run(probe.x, probe.frames));
}

TEST(SequenceStream, AReaderErrorReachesTheTrainerWithTheFileName) {
  auto load = [](const std::string& name) -> Sequence {
    if (name == "f4") throw Error("f4.npz: tgt_acc: missing (not a psp synth file?)");
    return load_toy(name);
  };
  SequenceStream stream(files(8, true), load, stream_params(0.002));
  Rnn net(config(), 1);
  try {
    net.train(stream, params());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f4.npz: tgt_acc"), std::string::npos) << e.what();
  }
  // a sequence that does not match the network is named as such, not trained on
  SequenceStream wrong(
      files(3, true), [](const std::string& n) { return toy_file(n, 1); }, stream_params(1));
  EXPECT_THROW(net.train(wrong, params()), Error);
}

long rss_kb() {
  long pages = 0, resident = 0;
  std::ifstream("/proc/self/statm") >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// The flat-memory check of issue 19: 240 MB of sequences stream through a 16 MB pool while a
// network trains on them; the process's resident memory is sampled on every file read.
TEST(SequenceStream, MemoryStaysFlatStreamingFifteenTimesTheLimit) {
  const int n = 240, frames = 41667;  // ~1.0 MB per sequence (6 floats a frame)
  std::mutex mu;
  long peak_kb = 0, reads = 0, after_first_epoch_kb = 0, peak_later_kb = 0;
  auto load = [&](const std::string& name) {
    Sequence s = toy_file(name, frames);
    std::lock_guard<std::mutex> lock(mu);
    const long r = rss_kb();
    peak_kb = std::max(peak_kb, r);
    if (++reads > n) peak_later_kb = std::max(peak_later_kb, r);
    return s;
  };
  std::vector<StreamFile> f;
  for (int k = 0; k < n; ++k) f.push_back({"f" + std::to_string(k), frames * 6 * 4 / 1e6});
  StreamParams sp = stream_params(16);
  sp.admit_per_step = 4, sp.read_ahead = 4;
  SequenceStream stream(f, load, sp);
  TrainParams p = params();
  p.epochs = 2, p.batch = 4, p.window = 20, p.lr = 1e-3;
  p.on_epoch = [&](int epoch) {
    if (epoch == 1) after_first_epoch_kb = rss_kb();
    return std::string();
  };
  Rnn net(config(), 1);
  const long before_kb = rss_kb();
  net.train(stream, p);
  const double streamed_mb = double(stream.stats().reads) * frames * 6 * 4 / 1e6;
  std::printf(
      "[ memory ] streamed %.0f MB (%ld reads) through a %.0f MB pool: resident memory %.1f MB "
      "before, at most %.1f MB while training (+%.1f MB), %.1f MB after epoch 1, at most %.1f MB "
      "in epoch 2\n",
      streamed_mb, stream.stats().reads, sp.memory_mb, before_kb / 1e3, peak_kb / 1e3,
      (peak_kb - before_kb) / 1e3, after_first_epoch_kb / 1e3, peak_later_kb / 1e3);
  EXPECT_GE(streamed_mb, 10 * sp.memory_mb);
  EXPECT_LE(stream.stats().peak_mb, sp.memory_mb);
  // pool (16) + read-ahead (4) + the sequences being decoded (2) + one step's copies and the
  // allocator's slack: well under what streamed (240 MB); flat from the first epoch to the next
  EXPECT_LT(peak_kb - before_kb, 48 * 1000);
  EXPECT_LT(peak_later_kb - after_first_epoch_kb, 12 * 1000);
}

}  // namespace
}  // namespace psp::nn
