#include "nn/distributed.h"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>

#include "core/error.h"
#include "core/field_check.h"
#include "core/text_reader.h"
#include "nn/distributed_impl.h"

namespace psp::nn {

namespace {

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  long x;
  if (!parse_long(v, x) || x < 0 || x > 65535)
    throw Error(std::string("environment ") + name + " = '" + v + "': a whole number expected");
  return int(x);
}

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(long(s * 1000)); }

}  // namespace

bool DistributedParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(world >= 1, "world", world, ">= 1")
      .need(rank >= 0 && rank < world, "rank", rank, "0 .. world - 1")
      .need(master_port > 0 && master_port < 65536, "master_port", master_port, "1 .. 65535")
      .need(timeout_s > 0, "timeout_s", timeout_s, "> 0 s")
      .ok();
}

DistributedParams distributed_from_env() {
  DistributedParams p;
  p.world = env_int("WORLD_SIZE", 1);
  p.rank = env_int("RANK", env_int("LOCAL_RANK", 0));
  if (const char* a = std::getenv("MASTER_ADDR"); a && *a) p.master_addr = a;
  p.master_port = env_int("MASTER_PORT", 29500);
  std::string err;
  if (!p.validate(&err)) throw Error("distributed job (RANK, WORLD_SIZE, MASTER_PORT): " + err);
  return p;
}

ProcessGroup::ProcessGroup(const DistributedParams& p)
    : params_(p), impl_(std::make_unique<Impl>()) {
  std::string err;
  if (!p.validate(&err)) throw Error("distributed job: " + err);
  // The store and Gloo write to the peers' sockets without MSG_NOSIGNAL: a peer that died would
  // kill this rank with SIGPIPE before it could report the failure (a rare race in
  // DistributedJob.AKilledRankEndsTheOtherAndOneRankResumes: exit 141 instead of 3). Ignored, the
  // write fails with EPIPE and the exchange throws, which train() reports.
  if (p.world > 1) std::signal(SIGPIPE, SIG_IGN);
  try {
    c10d::TCPStoreOptions o;
    o.port = std::uint16_t(p.master_port);
    o.isServer = p.rank == 0;
    o.numWorkers = size_t(p.world);
    o.waitWorkers = true;
    o.timeout = ms(p.timeout_s);
    impl_->store = c10::make_intrusive<c10d::TCPStore>(p.master_addr, o);
    auto opts = c10d::ProcessGroupGloo::Options::create(ms(p.timeout_s));
    opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(p.master_addr));
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, p.rank, p.world, opts);
  } catch (const std::exception& e) {
    throw Error("distributed job: rank " + std::to_string(p.rank) + " of " +
                std::to_string(p.world) + " cannot join " + p.master_addr + ":" +
                std::to_string(p.master_port) + ": " + e.what());
  }
}

ProcessGroup::~ProcessGroup() = default;

void ProcessGroup::barrier() {
  try {
    impl_->group->barrier()->wait();
  } catch (const std::exception& e) {
    throw Error("distributed job: rank " + std::to_string(rank()) +
                ": a peer is gone: " + e.what());
  }
}

GradientAverage::GradientAverage(ProcessGroup& g, const std::vector<torch::Tensor>& params)
    : group_(g) {
  // bucket caps as PyTorch's DDP (reducer.hpp's defaults); buckets in reverse parameter order,
  // the order in which the backward pass produces their gradients
  const std::vector<size_t> caps = {size_t(c10d::kDefaultFirstBucketBytes),
                                    size_t(c10d::kDefaultBucketBytesCap)};
  auto [buckets, limits] = c10d::compute_bucket_assignment_by_size(params, caps);
  std::reverse(buckets.begin(), buckets.end());
  std::reverse(limits.begin(), limits.end());
  reducer_ = std::make_unique<c10d::Reducer>(
      params, std::move(buckets), std::move(limits), g.impl().group,
      std::vector<bool>(params.size(), false), c10d::kDefaultBucketBytesCap,
      /*find_unused_parameters=*/true, /*gradient_as_bucket_view=*/false,
      std::unordered_map<size_t, std::string>{}, c10d::kDefaultFirstBucketBytes);
}

GradientAverage::~GradientAverage() = default;

void GradientAverage::before_backward(const torch::Tensor& output) {
  reducer_->prepare_for_forward();
  reducer_->prepare_for_backward({output});
}

void GradientAverage::backward(const torch::Tensor& loss) {
  try {
    loss.backward();
  } catch (const std::exception& e) {
    throw Error(
        "distributed training: rank " + std::to_string(group_.rank()) +
        ": the gradient exchange failed (a rank died or the connection was lost): " + e.what());
  }
}

void broadcast_parameters(ProcessGroup& g, const std::vector<torch::Tensor>& params) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& p : params) flat.push_back(p.detach().reshape({-1}));
  std::vector<torch::Tensor> bucket = {torch::cat(flat)};
  try {
    g.impl().group->broadcast(bucket)->wait();
  } catch (const std::exception& e) {
    throw Error("distributed training: rank " + std::to_string(g.rank()) +
                ": the start weights could not be shared: " + e.what());
  }
  int64_t at = 0;
  for (const torch::Tensor& p : params) {
    p.copy_(bucket[0].narrow(0, at, p.numel()).view_as(p));  // in place: the module's tensor
    at += p.numel();
  }
}

}  // namespace psp::nn
