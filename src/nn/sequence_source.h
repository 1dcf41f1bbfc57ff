// Where Rnn::train takes its windows from: every sequence in memory (small sets, the tests), or a
// stream over files that keeps a bounded pool resident (nn/sequence_stream.h, issue 19).
#pragma once

#include <random>
#include <vector>

#include "nn/rnn.h"

namespace psp::nn {

class SequenceSource {
 public:
  virtual ~SequenceSource() = default;
  /// Sequences in one epoch over all ranks: an epoch is this / (batch x world) steps.
  virtual long epoch_sequences() const = 0;
  /// Before the first step of every epoch (0-based; a resumed run starts at its epoch).
  virtual void begin_epoch(int /*epoch*/) {}
  /// Before every step. The sequences picked in a step stay valid until the next call.
  virtual void begin_step() {}
  /// One sequence for one window of the step, drawn with the trainer's `rng`.
  virtual const Sequence& pick(std::mt19937_64& rng) = 0;
};

/// Every sequence in memory, drawn uniformly; not owned.
class SequencesInMemory final : public SequenceSource {
 public:
  explicit SequencesInMemory(const std::vector<Sequence>& data) : data_(data) {}
  long epoch_sequences() const override { return long(data_.size()); }
  const Sequence& pick(std::mt19937_64& rng) override {
    return data_[std::uniform_int_distribution<size_t>(0, data_.size() - 1)(rng)];
  }

 private:
  const std::vector<Sequence>& data_;
};

}  // namespace psp::nn
