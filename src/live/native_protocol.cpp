#include "live/native_protocol.h"

#include <chrono>
#include <cmath>
#include <cstring>

namespace psp::live {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

constexpr char kMagic[4] = {'P', 'S', 'P', 'S'};

template <typename T>
void put(std::uint8_t*& p, T v) {  // little-endian on the x86 / ARM hosts we build for
  std::memcpy(p, &v, sizeof v);
  p += sizeof v;
}
template <typename T>
T get(const std::uint8_t*& p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  p += sizeof v;
  return v;
}
static_assert(sizeof(float) == 4 && sizeof(double) == 8, "IEEE floats expected");

}  // namespace

std::size_t encode_native(const SensorSample* s, int n, std::uint32_t sequence, std::uint8_t* buf) {
  std::uint8_t* p = buf;
  std::memcpy(p, kMagic, 4);
  p += 4;
  put<std::uint8_t>(p, kNativeVersion);
  put<std::uint8_t>(p, std::uint8_t(n));
  put<std::uint16_t>(p, 0);
  put<std::uint32_t>(p, sequence);
  put<std::uint32_t>(p, 0);
  for (int i = 0; i < n; ++i) {
    const SensorSample& x = s[i];
    put<std::uint8_t>(p, std::uint8_t(x.device));
    put<std::uint8_t>(
        p, std::uint8_t(std::uint8_t(x.acc_kind) | (x.has_gyro ? 4 : 0) | (x.calibrated ? 8 : 0)));
    put<std::uint16_t>(p, 0);
    put<double>(p, x.t_s);
    for (double v : {x.q.w(), x.q.x(), x.q.y(), x.q.z()}) put<float>(p, float(v));
    for (int k = 0; k < 3; ++k) put<float>(p, float(x.acc[k]));
    for (int k = 0; k < 3; ++k) put<float>(p, float(x.gyro[k]));
  }
  return std::size_t(p - buf);
}

DecodeStatus decode_native(const std::uint8_t* data, std::size_t size, SensorSample* out, int* n,
                           std::uint32_t* sequence) {
  *n = 0;
  if (size < kNativeHeaderBytes) return DecodeStatus::bad_size;
  if (std::memcmp(data, kMagic, 4) != 0) return DecodeStatus::bad_magic;
  const std::uint8_t* p = data + 4;
  if (get<std::uint8_t>(p) != kNativeVersion) return DecodeStatus::bad_version;
  const int count = get<std::uint8_t>(p);
  p += 2;
  *sequence = get<std::uint32_t>(p);
  p += 4;
  if (count < 1 || count > int(kNativeMaxSamples) ||
      size != kNativeHeaderBytes + std::size_t(count) * kNativeSampleBytes)
    return DecodeStatus::bad_size;
  for (int i = 0; i < count; ++i) {
    SensorSample& x = out[i];
    x.device = get<std::uint8_t>(p);
    const std::uint8_t flags = get<std::uint8_t>(p);
    p += 2;
    x.t_s = get<double>(p);
    float q[4], a[3], g[3];
    for (float& v : q) v = get<float>(p);
    for (float& v : a) v = get<float>(p);
    for (float& v : g) v = get<float>(p);
    x.q = Quat(q[0], q[1], q[2], q[3]);
    x.acc = Vec3(a[0], a[1], a[2]);
    x.gyro = Vec3(g[0], g[1], g[2]);
    if ((flags & 3) > 2) return DecodeStatus::bad_sample;
    x.acc_kind = AccKind(flags & 3);
    x.has_gyro = flags & 4;
    x.calibrated = flags & 8;
    const double norm = x.q.norm();
    // NaN acceleration / gyro is kept (held and counted downstream); a broken quaternion is not
    if (!std::isfinite(x.t_s) || !(std::abs(norm - 1) < 0.05)) return DecodeStatus::bad_sample;
    x.q.normalize();
  }
  *n = count;
  return DecodeStatus::ok;
}

}  // namespace psp::live
