// LibTorch's side of nn/distributed.h, for the two LibTorch files that need it (nn/rnn.cpp,
// nn/distributed.cpp): the store, the Gloo group and the bucketed gradient average.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/csrc/distributed/c10d/reducer.hpp>
#include <vector>

#include "nn/distributed.h"

namespace psp::nn {

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

/// Averages the gradients over the ranks during the backward pass: LibTorch's own DDP engine
/// (c10d::Reducer), which puts the parameters into buckets (1 MB first, then 25 MB, in reverse
/// order, as PyTorch's DistributedDataParallel does) and starts each bucket's allreduce as soon as
/// its gradients are ready, while the backward pass goes on; backward() returns with the averages
/// in place. Parameters that get no gradient in a step (an init net not used) count as zero.
class GradientAverage {
 public:
  GradientAverage(ProcessGroup& g, const std::vector<torch::Tensor>& params);
  ~GradientAverage();
  /// Before every loss.backward(): the outputs the loss comes from.
  void before_backward(const torch::Tensor& output);
  /// loss.backward() with the exchange; psp::Error naming the rank when a peer is gone or the
  /// timeout passes.
  void backward(const torch::Tensor& loss);

 private:
  ProcessGroup& group_;
  std::unique_ptr<c10d::Reducer> reducer_;
};

/// Rank 0's values of the parameters on every rank (same start whatever the seeds).
void broadcast_parameters(ProcessGroup& g, const std::vector<torch::Tensor>& params);

}  // namespace psp::nn
