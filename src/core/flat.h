// Vec3 / Mat3 to and from flat float arrays: the layout of every npz array and network input
// (row-major 3 x 3, x y z).
#pragma once

#include <vector>

#include "core/rotation.h"

namespace psp {

inline Mat3 mat_from(const float* p) {
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = p[r * 3 + c];
  return R;
}
inline Vec3 vec_from(const float* p) { return Vec3(p[0], p[1], p[2]); }
inline void put(const Vec3& v, float* p) {
  for (int k = 0; k < 3; ++k) p[k] = float(v[k]);
}
inline void put(const Mat3& R, float* p) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p[r * 3 + c] = float(R(r, c));
}
inline void append(std::vector<float>& v, const float* p, int n) { v.insert(v.end(), p, p + n); }

}  // namespace psp
