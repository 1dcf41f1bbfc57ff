// Writing numpy .npy arrays and .npz archives (zip of .npy, via libzip), readable by numpy.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace psp::io {

/// One array: float32 or int32/uint8 data in C order with its shape.
struct NpyArray {
  std::string name;   // key in the npz (without .npy)
  std::string dtype;  // "<f4", "<i4", "|u1"
  std::vector<std::int64_t> shape;
  std::vector<unsigned char> bytes;
};

NpyArray npy_f32(const std::string& name, const std::vector<float>& data,
                 std::vector<std::int64_t> shape);
NpyArray npy_i32(const std::string& name, const std::vector<std::int32_t>& data,
                 std::vector<std::int64_t> shape);
NpyArray npy_u8(const std::string& name, const std::vector<std::uint8_t>& data,
                std::vector<std::int64_t> shape);
/// A 0-d numpy string ('<U<n>', UTF-32LE, ASCII text): np.load(f)['gender'] == 'female', as AMASS
/// writes it.
NpyArray npy_str(const std::string& name, const std::string& ascii);

/// The .npy bytes (format version 1.0, header padded to 64 bytes).
std::string npy_bytes(const NpyArray& a);

/// Writes an .npz (deflate-compressed when `compress`); replaced only when complete.
void write_npz(const std::string& path, const std::vector<NpyArray>& arrays, bool compress = true);

/// The values of a float16 / float32 / float64 array as doubles; psp::Error naming path and key
/// otherwise.
std::vector<double> npy_doubles(const NpyArray& a, const std::string& path);

/// Reads back the names and shapes of an .npz written by write_npz (for tests and checks).
std::vector<NpyArray> read_npz(const std::string& path);

}  // namespace psp::io
