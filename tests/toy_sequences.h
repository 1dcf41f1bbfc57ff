// Toy training sequences named "f<k>" for the stream tests (a delayed copy of the input).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "nn/sequence_stream.h"

namespace psp::nn::toy {

constexpr int kIn = 4, kOut = 2;

// file "f<k>" holds a toy sequence: y is a delayed copy of x (as nn_test's toy)
inline Sequence toy_file(const std::string& name, int frames) {
  const int seed = std::stoi(name.substr(1));
  Sequence s;
  s.frames = frames;
  s.x.reserve(size_t(frames) * kIn);
  s.y.reserve(size_t(frames) * kOut);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < kIn; ++k) s.x.push_back(float(std::sin(0.1 * t * (k + 1) + seed)));
    for (int k = 0; k < kOut; ++k)
      s.y.push_back(0.5f * s.x[size_t(std::max(t - 2, 0) * kIn + k % kIn)]);
  }
  return s;
}
inline int frames_of(int k) { return 40 + 5 * (k % 7); }

inline std::vector<StreamFile> files(int n, bool sizes_known) {
  std::vector<StreamFile> f;
  for (int k = 0; k < n; ++k)
    f.push_back({"f" + std::to_string(k),
                 sizes_known ? double(frames_of(k)) * (kIn + kOut) * 4 / 1e6 : -1.0});
  return f;
}
Sequence load_toy(const std::string& name) {
  return toy_file(name, frames_of(std::stoi(name.substr(1))));
}

}  // namespace psp::nn::toy
