// Data-parallel training across processes and machines (issue 19) on LibTorch's own distributed
// engine: a c10d process group with the Gloo backend, rendezvous through c10d's TCPStore, started
// the way PyTorch jobs are (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT; LOCAL_RANK alone means one
// machine), so Slurm, Kubernetes or an ssh loop can start it with nothing of ours in between
// (docs/distributed.md). Rnn::train averages the gradients of every step over the ranks
// (TrainParams::group). No LibTorch in this header.
#pragma once

#include <memory>
#include <string>

namespace psp::nn {

struct DistributedParams {
  int rank = 0, world = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  double timeout_s = 60;  // a rank that does not answer within this ends the job with a message
  bool validate(std::string* error) const;
};

/// The job's layout from the environment (world 1 when WORLD_SIZE is unset); psp::Error naming
/// the variable when one is malformed.
DistributedParams distributed_from_env();

/// One rank's membership of the job: owns the store connection and the Gloo process group.
class ProcessGroup {
 public:
  /// Joins the job (rank 0 serves the store); blocks until every rank has joined or the timeout.
  explicit ProcessGroup(const DistributedParams& params);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;
  int rank() const { return params_.rank; }
  int world() const { return params_.world; }
  const DistributedParams& params() const { return params_; }
  /// Every rank waits here for the others (psp::Error after the timeout).
  void barrier();

  struct Impl;  // LibTorch's objects (nn/rnn.cpp and nn/distributed.cpp use them)
  Impl& impl() const { return *impl_; }

 private:
  DistributedParams params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace psp::nn
