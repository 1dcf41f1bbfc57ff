#include "io/npz.h"

#include <zip.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>

#include "core/error.h"
#include "core/half.h"

namespace psp::io {

namespace {

std::int64_t count(const std::vector<std::int64_t>& shape) {
  return std::accumulate(shape.begin(), shape.end(), std::int64_t(1),
                         std::multiplies<std::int64_t>());
}

template <typename T>
NpyArray make(const std::string& name, const char* dtype, const std::vector<T>& data,
              std::vector<std::int64_t> shape) {
  if (count(shape) != std::int64_t(data.size()))
    throw Error("npy " + name + ": shape does not match the data size");
  NpyArray a{name, dtype, std::move(shape), {}};
  a.bytes.resize(data.size() * sizeof(T));
  if (!data.empty())
    std::memcpy(a.bytes.data(), data.data(), a.bytes.size());  // little-endian host
  return a;
}

}  // namespace

NpyArray npy_f32(const std::string& n, const std::vector<float>& d, std::vector<std::int64_t> s) {
  return make(n, "<f4", d, std::move(s));
}
NpyArray npy_i32(const std::string& n, const std::vector<std::int32_t>& d,
                 std::vector<std::int64_t> s) {
  return make(n, "<i4", d, std::move(s));
}
NpyArray npy_u8(const std::string& n, const std::vector<std::uint8_t>& d,
                std::vector<std::int64_t> s) {
  return make(n, "|u1", d, std::move(s));
}

NpyArray npy_str(const std::string& n, const std::string& text) {
  NpyArray a{n, "<U" + std::to_string(std::max<size_t>(1, text.size())), {}, {}};
  a.bytes.assign(4 * std::max<size_t>(1, text.size()), 0);
  for (size_t i = 0; i < text.size(); ++i) a.bytes[4 * i] = static_cast<unsigned char>(text[i]);
  return a;
}

std::string npy_bytes(const NpyArray& a) {
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i)
    shape += std::to_string(a.shape[i]) + (a.shape.size() == 1      ? ","
                                           : i + 1 < a.shape.size() ? ", "
                                                                    : "");
  shape += ")";
  std::string header =
      "{'descr': '" + a.dtype + "', 'fortran_order': False, 'shape': " + shape + ", }";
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
    const zip_int64_t idx =
        src ? zip_file_add(z, (a.name + ".npy").c_str(), src, ZIP_FL_OVERWRITE) : -1;
    if (idx < 0) {
      if (src) zip_source_free(src);
      zip_discard(z);
      std::remove(tmp.c_str());
      throw Error(path + ": cannot add " + a.name);
    }
    zip_set_file_compression(z, zip_uint64_t(idx), compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
  }
  if (zip_close(z) != 0) {
    const std::string msg = zip_strerror(z);
    zip_discard(z);
    std::remove(tmp.c_str());
    throw Error(path + ": " + msg);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());  // the temporary never outlives a failed write
    throw Error(path + ": cannot replace file");
  }
}

namespace {

// Limits on what a file may make us allocate: the largest array PSP writes is a few hundred MB
// (an hour of a recording is ~50 MB); a 2 MB "decompression bomb" inflated to 4.35 GB before.
constexpr std::uint64_t kMaxEntryBytes = 1ull << 30, kMaxTotalBytes = 2ull << 30;

// bytes per element of a numpy descr ('<f4' -> 4, '<U6' -> 24), 0 if unknown
std::int64_t itemsize(const std::string& descr) {
  if (descr.size() < 3) return 0;
  std::int64_t n = 0;
  for (size_t i = 2; i < descr.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(descr[i])) || n > 1000000) return 0;
    n = n * 10 + (descr[i] - '0');
  }
  return descr[1] == 'U' ? 4 * n : n;
}

// one .npy entry: header fields checked, shape against the data size (psp::Error on problems)
NpyArray parse_npy(const std::string& path, const std::string& entry, const std::string& buf) {
  const std::string where = path + ": " + entry + ": ";
  if (buf.size() < 10 || buf.compare(0, 6, "\x93NUMPY") != 0) throw Error(where + "not an .npy");
  const int major = static_cast<unsigned char>(buf[6]);
  size_t hlen = 0, start = 0;
  if (major == 1) {
    hlen = size_t(static_cast<unsigned char>(buf[8])) |
           (size_t(static_cast<unsigned char>(buf[9])) << 8),
    start = 10;
  } else if ((major == 2 || major == 3) && buf.size() >= 12) {
    for (int k = 0; k < 4; ++k)
      hlen |= size_t(static_cast<unsigned char>(buf[size_t(8 + k)])) << (8 * k);
    start = 12;
  } else {
    throw Error(where + "unsupported .npy version " + std::to_string(major));
  }
  if (hlen > buf.size() - start) throw Error(where + "header longer than the entry");
  const std::string header = buf.substr(start, hlen);
  NpyArray a;
  a.name = entry.size() > 4 && entry.compare(entry.size() - 4, 4, ".npy") == 0
               ? entry.substr(0, entry.size() - 4)
               : entry;
  const size_t d = header.find("'descr': '");
  const size_t d_end = d == std::string::npos ? d : header.find('\'', d + 10);
  if (d_end == std::string::npos) throw Error(where + "descr: missing");
  a.dtype = header.substr(d + 10, d_end - d - 10);
  if (header.find("'fortran_order': True") != std::string::npos)
    throw Error(where + "fortran_order: True is not supported (save with np.ascontiguousarray)");
  const size_t s0 = header.find("'shape': (");
  const size_t s1 = s0 == std::string::npos ? s0 : header.find(')', s0 + 10);
  if (s1 == std::string::npos) throw Error(where + "shape: missing");
  const std::string sh = header.substr(s0 + 10, s1 - s0 - 10);
  std::int64_t elements = 1;
  for (size_t q = 0; q < sh.size();) {
    size_t c = sh.find(',', q);
    if (c == std::string::npos) c = sh.size();
    std::int64_t v = 0;
    bool digits = false;
    for (size_t i = q; i < c; ++i) {
      const char ch = sh[i];
      if (ch == ' ' || ch == 'L') continue;
      if (!std::isdigit(static_cast<unsigned char>(ch)) || v > (std::int64_t(1) << 40))
        throw Error(where + "shape: not a size: (" + sh + ")");
      v = v * 10 + (ch - '0');
      digits = true;
    }
    if (digits) {
      a.shape.push_back(v);
      elements = v == 0 ? 0
                        : (elements > (std::int64_t(1) << 40) / v ? (std::int64_t(1) << 40)
                                                                  : elements * v);
    }
    q = c + 1;
  }
  const size_t data = buf.size() - start - hlen;
  const std::int64_t item = itemsize(a.dtype);
  if (item > 0 && std::uint64_t(elements) * std::uint64_t(item) != data)
    throw Error(where + "shape (" + sh + ") of " + a.dtype + " needs " +
                std::to_string(elements * item) + " bytes, the entry has " + std::to_string(data));
  a.bytes.assign(buf.begin() + long(start + hlen), buf.end());
  return a;
}

}  // namespace

std::vector<NpyArray> read_npz(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": no such file");
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  if (!z) throw Error(path + ": not an npz (zip) file");
  std::vector<NpyArray> out;
  std::uint64_t total = 0;
  try {
    const zip_int64_t n = zip_get_num_entries(z, 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      zip_stat_t st;
      zip_stat_init(&st);
      if (zip_stat_index(z, zip_uint64_t(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE) ||
          !(st.valid & ZIP_STAT_NAME))
        throw Error(path + ": entry " + std::to_string(i) + ": unreadable");
      const std::string name = st.name;  // copied: st.name dies with the archive
      if (st.size > kMaxEntryBytes || total + st.size > kMaxTotalBytes)
        throw Error(path + ": " + name + ": inflates to " + std::to_string(st.size) +
                    " bytes, more than PSP reads (" + std::to_string(kMaxEntryBytes >> 20) +
                    " MB per array, " + std::to_string(kMaxTotalBytes >> 20) + " MB in all)");
      total += st.size;
      std::string buf(size_t(st.size), '\0');
      zip_file_t* f = zip_fopen_index(z, zip_uint64_t(i), 0);
      const bool ok =
          f && (st.size == 0 || zip_fread(f, buf.data(), st.size) == zip_int64_t(st.size));
      if (f) zip_fclose(f);
      if (!ok) throw Error(path + ": cannot read " + name);
      out.push_back(parse_npy(path, name, buf));
    }
  } catch (...) {
    zip_close(z);
    throw;
  }
  zip_close(z);
  return out;
}

std::vector<double> npy_doubles(const NpyArray& a, const std::string& path) {
  std::vector<double> v;
  if (a.dtype == "<f4") {
    std::vector<float> f(a.bytes.size() / 4);
    if (!f.empty()) std::memcpy(f.data(), a.bytes.data(), f.size() * 4);  // memcpy from null is UB
    v.assign(f.begin(), f.end());
  } else if (a.dtype == "<f8") {
    v.resize(a.bytes.size() / 8);
    if (!v.empty()) std::memcpy(v.data(), a.bytes.data(), v.size() * 8);
  } else if (a.dtype == "<f2") {  // psp shrink-models' weights
    v.resize(a.bytes.size() / 2);
    for (size_t i = 0; i < v.size(); ++i) {
      std::uint16_t h;
      std::memcpy(&h, a.bytes.data() + 2 * i, 2);
      v[i] = half_to_float(h);
    }
  } else {
    throw Error(path + ": " + a.name + ": dtype " + a.dtype +
                " (float16, float32 or float64 expected)");
  }
  return v;
}

}  // namespace psp::io
