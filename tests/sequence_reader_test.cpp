// The training-data reader without a trainer (issue 19; torch-free, so it also runs under the
// sanitizers): a bounded pool, one pass per epoch in a shuffled order, ranks' disjoint shards, a
// shard of unknown size that turns out to fit, a reader's error at the trainer's next call.
#include <gtest/gtest.h>

#include <mutex>
#include <random>
#include <set>

#include "core/error.h"
#include "toy_sequences.h"

namespace psp::nn {
namespace {

using namespace toy;

StreamParams reader_params(double memory_mb) {
  StreamParams s;
  s.memory_mb = memory_mb;
  s.admit_per_step = 2;
  s.read_ahead = 3;
  return s;
}

TEST(SequenceStream, StreamsThroughABoundedPoolOnePassPerEpoch) {
  const int n = 40;
  std::mutex mu;
  std::vector<std::string> read;
  auto load = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(mu);
    read.push_back(name);
    return load_toy(name);
  };
  const double budget = 10 * 45 * (kIn + kOut) * 4 / 1e6;  // ~10 of the 40 sequences
  StreamParams sp = reader_params(budget);
  sp.threads = 1;  // reads in claim order, for the check below
  SequenceStream stream(files(n, true), load, sp);
  EXPECT_FALSE(stream.stats().resident);
  std::mt19937_64 rng(1);
  std::set<std::string> epoch0;
  stream.begin_epoch(0);
  const long prefill = stream.stats().reads;
  EXPECT_GE(prefill, 8);
  EXPECT_LE(prefill, 13);
  for (int step = 0; step < n / 2; ++step) {  // an epoch: 40 sequences / batch 2
    stream.begin_step();
    for (int b = 0; b < 2; ++b) EXPECT_GE(stream.pick(rng).frames, 40);
    EXPECT_LE(stream.stats().resident_mb, budget + 1e-12);
  }
  // 2 sequences enter per step (the first is the one the fill read but had no room for)
  EXPECT_EQ(stream.stats().reads, prefill - 1 + n);
  std::lock_guard<std::mutex> lock(mu);
  // in order of the epoch's shuffled list, cycling: the first 40 reads are every file once
  epoch0.insert(read.begin(), read.begin() + n);
  EXPECT_EQ(epoch0.size(), size_t(n));
  EXPECT_NE(read[0], "f0");  // shuffled
  EXPECT_LE(stream.stats().peak_mb, budget + 1e-12);
}

TEST(SequenceStream, RanksReadDisjointShardsCoveringTheFiles) {
  std::set<std::string> seen[2];
  for (int r = 0; r < 2; ++r) {
    StreamParams sp = reader_params(100);
    sp.rank = r, sp.world = 2;
    std::mutex mu;
    SequenceStream s(
        files(9, true),
        [&](const std::string& name) {
          std::lock_guard<std::mutex> lock(mu);
          seen[r].insert(name);
          return load_toy(name);
        },
        sp);
    EXPECT_EQ(s.epoch_sequences(), 9);  // steps per epoch agree on every rank
    s.begin_epoch(0);
    EXPECT_EQ(s.stats().shard_files, r == 0 ? 5 : 4);
  }
  EXPECT_EQ(seen[0].size() + seen[1].size(), 9u);
  for (const std::string& f : seen[0]) EXPECT_FALSE(seen[1].count(f)) << f;
}

TEST(SequenceStream, UnknownSizesStreamUntilTheShardTurnsOutToFit) {
  SequenceStream s(files(6, false), load_toy, reader_params(100));
  EXPECT_FALSE(s.stats().resident);
  s.begin_epoch(0);
  EXPECT_TRUE(s.stats().resident);
  s.begin_step();
  s.begin_epoch(1);
  EXPECT_EQ(s.stats().reads, 6);
}

TEST(SequenceStream, AReaderErrorReachesTheNextCallWithTheFileName) {
  auto load = [](const std::string& name) -> Sequence {
    if (name == "f4") throw Error("f4.npz: tgt_imu_acc: missing (not a psp synth file?)");
    return load_toy(name);
  };
  SequenceStream stream(files(8, true), load, reader_params(0.002));
  std::mt19937_64 rng(1);
  try {
    stream.begin_epoch(0);
    for (int k = 0; k < 8; ++k) stream.begin_step();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("f4.npz: tgt_imu_acc"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace psp::nn
