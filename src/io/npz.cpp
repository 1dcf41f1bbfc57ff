#include "io/npz.h"

#include <zip.h>

#include <cstdio>
#include <cstring>
#include <numeric>

#include "core/error.h"

namespace psp::io {

namespace {

std::int64_t count(const std::vector<std::int64_t>& shape) {
  return std::accumulate(shape.begin(), shape.end(), std::int64_t(1), std::multiplies<std::int64_t>());
}

template <typename T>
NpyArray make(const std::string& name, const char* dtype, const std::vector<T>& data, std::vector<std::int64_t> shape) {
  if (count(shape) != std::int64_t(data.size()))
    throw Error("npy " + name + ": shape does not match the data size");
  NpyArray a{name, dtype, std::move(shape), {}};
  a.bytes.resize(data.size() * sizeof(T));
  if (!data.empty()) std::memcpy(a.bytes.data(), data.data(), a.bytes.size());  // little-endian host
  return a;
}

}  // namespace

NpyArray npy_f32(const std::string& n, const std::vector<float>& d, std::vector<std::int64_t> s) { return make(n, "<f4", d, std::move(s)); }
NpyArray npy_i32(const std::string& n, const std::vector<std::int32_t>& d, std::vector<std::int64_t> s) { return make(n, "<i4", d, std::move(s)); }
NpyArray npy_u8(const std::string& n, const std::vector<std::uint8_t>& d, std::vector<std::int64_t> s) { return make(n, "|u1", d, std::move(s)); }

std::string npy_bytes(const NpyArray& a) {
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i) shape += std::to_string(a.shape[i]) + (a.shape.size() == 1 ? "," : i + 1 < a.shape.size() ? ", " : "");
  shape += ")";
  std::string header = "{'descr': '" + a.dtype + "', 'fortran_order': False, 'shape': " + shape + ", }";
  const size_t total = 10 + header.size() + 1;
  header += std::string((64 - total % 64) % 64, ' ') + "\n";
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  const std::uint16_t len = std::uint16_t(header.size());
  out += char(len & 0xff);
  out += char(len >> 8);
  out += header;
  out.append(reinterpret_cast<const char*>(a.bytes.data()), a.bytes.size());
  return out;
}

void write_npz(const std::string& path, const std::vector<NpyArray>& arrays, bool compress) {
  const std::string tmp = path + ".tmp";
  std::remove(tmp.c_str());
  int err = 0;
  zip_t* z = zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!z) throw Error(path + ": cannot create zip (libzip error " + std::to_string(err) + ")");
  std::vector<std::string> buffers;  // libzip reads the sources at zip_close
  buffers.reserve(arrays.size());
  for (const NpyArray& a : arrays) {
    buffers.push_back(npy_bytes(a));
    zip_source_t* src = zip_source_buffer(z, buffers.back().data(), buffers.back().size(), 0);
    const zip_int64_t idx = src ? zip_file_add(z, (a.name + ".npy").c_str(), src, ZIP_FL_OVERWRITE) : -1;
    if (idx < 0) {
      if (src) zip_source_free(src);
      zip_discard(z);
      throw Error(path + ": cannot add " + a.name);
    }
    zip_set_file_compression(z, zip_uint64_t(idx), compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  }
  if (zip_close(z) != 0) {
    const std::string msg = zip_strerror(z);
    zip_discard(z);
    throw Error(path + ": " + msg);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw Error(path + ": cannot replace file");
}

std::vector<NpyArray> read_npz(const std::string& path) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  if (!z) throw Error(path + ": cannot open zip");
  std::vector<NpyArray> out;
  const zip_int64_t n = zip_get_num_entries(z, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_index(z, zip_uint64_t(i), 0, &st);
    std::string buf(size_t(st.size), '\0');
    zip_file_t* f = zip_fopen_index(z, zip_uint64_t(i), 0);
    if (!f || zip_fread(f, buf.data(), st.size) != zip_int64_t(st.size)) {
      if (f) zip_fclose(f);
      zip_close(z);
      throw Error(path + ": cannot read " + st.name);
    }
    zip_fclose(f);
    if (buf.size() < 10 || buf.compare(0, 6, "\x93NUMPY") != 0) {
      zip_close(z);
      throw Error(path + ": " + st.name + " is not an .npy");
    }
    const size_t hlen = size_t(static_cast<unsigned char>(buf[8])) | (size_t(static_cast<unsigned char>(buf[9])) << 8);
    const std::string header = buf.substr(10, hlen);
    NpyArray a;
    a.name = std::string(st.name).substr(0, std::strlen(st.name) - 4);
    const size_t d = header.find("'descr': '") + 10;
    a.dtype = header.substr(d, header.find('\'', d) - d);
    const size_t s0 = header.find("'shape': (") + 10, s1 = header.find(')', s0);
    std::string sh = header.substr(s0, s1 - s0);
    for (size_t p = 0; p < sh.size();) {
      size_t c = sh.find(',', p);
      if (c == std::string::npos) c = sh.size();
      const std::string num = sh.substr(p, c - p);
      if (num.find_first_not_of(' ') != std::string::npos) a.shape.push_back(std::stoll(num));
      p = c + 1;
    }
    a.bytes.assign(buf.begin() + long(10 + hlen), buf.end());
    out.push_back(std::move(a));
  }
  zip_close(z);
  return out;
}

std::vector<double> npy_doubles(const NpyArray& a, const std::string& path) {
  std::vector<double> v;
  if (a.dtype == "<f4") {
    std::vector<float> f(a.bytes.size() / 4);
    std::memcpy(f.data(), a.bytes.data(), f.size() * 4);
    v.assign(f.begin(), f.end());
  } else if (a.dtype == "<f8") {
    v.resize(a.bytes.size() / 8);
    std::memcpy(v.data(), a.bytes.data(), v.size() * 8);
  } else {
    throw Error(path + ": " + a.name + ": dtype " + a.dtype + " (float32 or float64 expected)");
  }
  return v;
}

}  // namespace psp::io
