#include "live/osc.h"

#include <cstring>

#include "core/error.h"

namespace psp::live {

namespace {
std::size_t pad4(std::size_t n) { return (n + 3) & ~std::size_t(3); }
std::uint32_t be32(std::uint32_t v) { return __builtin_bswap32(v); }
}  // namespace

void OscWriter::put(const void* p, std::size_t k) {
  if (n_ + k > cap_) {
    overflow_ = true;
    return;
  }
  std::memcpy(buf_ + n_, p, k);
  n_ += k;
}

void OscWriter::put_padded_string(const char* s) {
  const std::size_t len = std::strlen(s), total = pad4(len + 1);
  static const std::uint8_t zeros[4] = {};
  put(s, len);
  put(zeros, total - len);
}

void OscWriter::begin_bundle() {
  clear();
  put("#bundle\0", 8);
  const std::uint32_t tt[2] = {0, be32(1)};
  put(tt, 8);
  in_bundle_ = true;
}

void OscWriter::begin_message(const char* address, const char* tags) {
  if (in_bundle_) {
    msg_start_ = long(n_);
    const std::uint32_t placeholder = 0;
    put(&placeholder, 4);
  }
  put_padded_string(address);
  char t[64] = ",";
  std::strncat(t, tags, sizeof t - 2);
  put_padded_string(t);
}

void OscWriter::add_int(std::int32_t v) {
  const std::uint32_t b = be32(std::uint32_t(v));
  put(&b, 4);
}

void OscWriter::add_float(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  u = be32(u);
  put(&u, 4);
}

void OscWriter::add_string(const char* s) { put_padded_string(s); }

void OscWriter::end_message() {
  if (in_bundle_ && msg_start_ >= 0 && !overflow_) {
    const std::uint32_t size = be32(std::uint32_t(n_ - std::size_t(msg_start_) - 4));
    std::memcpy(buf_ + msg_start_, &size, 4);
  }
  msg_start_ = -1;
}

namespace {

struct Cursor {
  const std::uint8_t* p;
  std::size_t left;
  std::string str() {
    const void* z = std::memchr(p, 0, left);
    if (!z) throw Error("OSC: unterminated string");
    const std::size_t len = std::size_t(static_cast<const std::uint8_t*>(z) - p),
                      total = pad4(len + 1);
    if (total > left) throw Error("OSC: string padding past the end");
    std::string s(reinterpret_cast<const char*>(p), len);
    p += total, left -= total;
    return s;
  }
  std::uint32_t u32() {
    if (left < 4) throw Error("OSC: argument past the end");
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    p += 4, left -= 4;
    return be32(v);
  }
};

void parse_into(const std::uint8_t* data, std::size_t size, std::vector<OscMessage>& out,
                int depth) {
  if (depth > 4) throw Error("OSC: bundles nested too deep");
  Cursor c{data, size};
  if (size >= 8 && std::memcmp(data, "#bundle\0", 8) == 0) {
    if (size < 16) throw Error("OSC: bundle without a time tag");
    c.p += 16, c.left -= 16;
    while (c.left > 0) {
      const std::uint32_t n = c.u32();
      if (n > c.left || n % 4)
        throw Error("OSC: bundle element size " + std::to_string(n) + " is wrong");
      parse_into(c.p, n, out, depth + 1);
      c.p += n, c.left -= n;
    }
    return;
  }
  OscMessage m;
  m.address = c.str();
  if (m.address.empty() || m.address[0] != '/') throw Error("OSC: address must start with '/'");
  const std::string tags = c.str();
  if (tags.empty() || tags[0] != ',')
    throw Error("OSC: " + m.address + ": type tags must start with ','");
  m.types = tags.substr(1);
  for (char t : m.types) {
    if (t == 'i')
      m.args.emplace_back(std::int32_t(c.u32()));
    else if (t == 'f') {
      const std::uint32_t u = c.u32();
      float f;
      std::memcpy(&f, &u, 4);
      m.args.emplace_back(f);
    } else if (t == 's')
      m.args.emplace_back(c.str());
    else
      throw Error("OSC: " + m.address + ": unsupported type tag '" + std::string(1, t) + "'");
  }
  out.push_back(std::move(m));
}

}  // namespace

std::vector<OscMessage> parse_osc(const std::uint8_t* data, std::size_t size) {
  std::vector<OscMessage> out;
  parse_into(data, size, out, 0);
  return out;
}

}  // namespace psp::live
