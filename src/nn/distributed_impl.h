// LibTorch's side of nn/distributed.h, for the two LibTorch files that need it (nn/rnn.cpp,
// nn/distributed.cpp): the store, the Gloo group and the bucketed gradient average.
#pragma once

#include <torch/torch.h>

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <vector>

#include "nn/distributed.h"

namespace psp::nn {

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

/// Averages the gradients over the ranks: one flat bucket, one allreduce (psp::Error naming the
/// rank when a peer is gone or the timeout passes).
void average_gradients(ProcessGroup& g, const std::vector<torch::Tensor>& params);

/// Rank 0's values of the parameters on every rank (same start whatever the seeds).
void broadcast_parameters(ProcessGroup& g, const std::vector<torch::Tensor>& params);

}  // namespace psp::nn
