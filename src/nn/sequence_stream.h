// Training sequences streamed from files with bounded memory (issue 19): reader threads decode
// files ahead of the trainer into a pool of at most `memory_mb`; every step a few new sequences
// enter it and the oldest leave, so an epoch passes over this rank's shard once however large the
// data set is. A shard that fits is read once and drawn exactly like SequencesInMemory (same
// order, same draws: the weights equal an in-memory run's).
//
// Deterministic: the epoch's file order comes from (seed, epoch) and the pool changes only between
// steps in that order, whatever the reader threads' timing, so a resumed run equals an
// uninterrupted one.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nn/sequence_source.h"

namespace psp::nn {

struct StreamParams {
  double memory_mb = 4000;  // resident sequences at most; a shard above it streams
  int read_ahead = 8;       // sequences decoded ahead of the trainer (on top of memory_mb)
  int threads = 2;          // reader threads (decoding a synthesized clip is the slow part)
  int admit_per_step = 16;  // entering the pool per step: the per-rank batch = one pass per epoch
  int rank = 0, world = 1;  // this rank reads files i with i % world == rank
  std::uint64_t seed = 1;   // the epochs' file orders
  bool validate(std::string* error) const;
};

struct StreamFile {
  std::string path;
  double mb = -1;  // the sequence's size, or an upper bound of it; < 0 unknown (then it streams)
};

struct StreamStats {
  bool resident = false;                         // the shard fits: read once
  long shard_files = 0, reads = 0, skipped = 0;  // skipped: fewer than 2 frames
  double resident_mb = 0, peak_mb = 0;           // the pool now / at most
  double wait_s = 0;                             // the trainer waiting for the readers
};

class SequenceStream final : public SequenceSource {
 public:
  /// Reads one file's sequence (on a reader thread); its exceptions reach the trainer.
  using Loader = std::function<Sequence(const std::string& path)>;
  SequenceStream(const std::vector<StreamFile>& files, Loader load, const StreamParams& params);
  ~SequenceStream() override;
  SequenceStream(const SequenceStream&) = delete;
  SequenceStream& operator=(const SequenceStream&) = delete;

  long epoch_sequences() const override;
  void begin_epoch(int epoch) override;
  void begin_step() override;
  const Sequence& pick(std::mt19937_64& rng) override;
  StreamStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Megabytes a sequence holds (its floats).
double sequence_mb(const Sequence& s);

}  // namespace psp::nn
