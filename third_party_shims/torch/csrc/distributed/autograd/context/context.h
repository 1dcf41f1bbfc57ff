// Debian's libtorch-dev 1.13 ships c10d/reducer.hpp (LibTorch's DDP engine, in libtorch_cpu) but
// not this header it includes, which only names the distributed-autograd context. Reducer holds
// a shared_ptr to it and an atomic pointer (sizes independent of the class) and never lets a
// caller touch it, so these declarations, matching PyTorch 1.13's context.h, are all a caller
// needs. CMake adds this folder only when the real header is missing (nn/distributed_impl.h).
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <memory>

namespace torch::distributed::autograd {

class DistAutogradContext {
 public:
  using GradCallback = std::function<bool(at::Tensor&)>;
};
using ContextPtr = std::shared_ptr<DistAutogradContext>;

}  // namespace torch::distributed::autograd
