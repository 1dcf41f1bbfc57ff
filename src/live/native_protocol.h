// PSP's native UDP sensor protocol, version 1 (docs/live.md): little-endian datagrams of 1-16
// samples, each with sensor id, timestamp, orientation (w, x, y, z), acceleration (kind flagged)
// and angular velocity. `psp send` writes it; `psp live --source udp:PORT` reads it.
//   header  16 B: magic "PSPS", version u8 = 1, count u8, reserved u16, sequence u32, reserved u32
//   sample  52 B: sensor u8, flags u8, reserved u16, time f64 (s), qw qx qy qz f32,
//                 ax ay az f32 (m/s^2), gx gy gz f32 (rad/s)
//   flags: bits 0-1 AccKind, bit 2 gyro valid, bit 3 calibrated (q = R_MB, acc / gyro in M)
#pragma once

#include <cstddef>
#include <cstdint>

#include "live/sensor_sample.h"

namespace psp::live {

constexpr std::uint8_t kNativeVersion = 1;
constexpr std::size_t kNativeHeaderBytes = 16, kNativeSampleBytes = 52, kNativeMaxSamples = 16;
constexpr std::size_t kNativeMaxBytes = kNativeHeaderBytes + kNativeMaxSamples * kNativeSampleBytes;

/// Writes a datagram of n samples (device = sensor id 0-255) into buf (>= kNativeMaxBytes);
/// returns its size.
std::size_t encode_native(const SensorSample* samples, int n, std::uint32_t sequence,
                          std::uint8_t* buf);

enum class DecodeStatus { ok, bad_size, bad_magic, bad_version, bad_sample };

/// Decodes a datagram into out[0..*n) (capacity kNativeMaxSamples); device = sensor id. Samples
/// with a non-unit or non-finite quaternion make the datagram bad_sample (nothing is returned).
DecodeStatus decode_native(const std::uint8_t* data, std::size_t size, SensorSample* out, int* n,
                           std::uint32_t* sequence);

}  // namespace psp::live
