// IEEE 754 half precision (binary16) <-> float, for network weights stored at half the size
// (`psp shrink-models`; nn/fast_net.h reads either). Round to nearest even; out-of-range values
// become +-infinity, NaN stays NaN.
#pragma once

#include <cstdint>
#include <cstring>

namespace psp {

inline float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
  const std::uint32_t exp = (h >> 10) & 0x1fu, man = h & 0x3ffu;
  std::uint32_t bits;
  if (exp == 0x1f) {
    bits = sign | 0x7f800000u | (man << 13);  // infinity, NaN
  } else if (exp != 0) {
    bits = sign | ((exp + 112) << 23) | (man << 13);  // normal: rebias 15 -> 127
  } else if (man == 0) {
    bits = sign;  // +-0
  } else {  // subnormal: man x 2^-24 = 1.f x 2^(-14 - k) once shifted k times to the implicit bit
    std::uint32_t m = man, k = 0;
    while (!(m & 0x400u)) m <<= 1, ++k;
    bits = sign | ((113 - k) << 23) | ((m & 0x3ffu) << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

inline std::uint16_t float_to_half(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  const std::uint16_t sign = std::uint16_t((x >> 16) & 0x8000u);
  const std::uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u)  // infinity, NaN (kept quiet)
    return std::uint16_t(sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u));
  if (abs >= 0x477ff000u) return std::uint16_t(sign | 0x7c00u);  // rounds above 65504
  if (abs < 0x33000001u) return sign;                            // below half the least subnormal
  const int exp = int(abs >> 23) - 127;
  std::uint32_t man = (abs & 0x7fffffu) | 0x800000u;  // with the implicit bit
  // the half's mantissa: shift so that the implicit bit lands at bit 10 (normal) or below it
  const int shift = exp >= -14 ? 13 : 13 + (-14 - exp);
  const std::uint32_t kept = man >> shift, rest = man & ((1u << shift) - 1),
                      half = 1u << (shift - 1);
  std::uint32_t h = kept + (rest > half || (rest == half && (kept & 1u)));  // nearest, ties even
  if (exp >= -14)
    h = (std::uint32_t(exp + 15) << 10) + (h - 0x400u);  // a carry into the exponent is right
  return std::uint16_t(sign | h);
}

}  // namespace psp
