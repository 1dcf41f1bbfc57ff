// OSC 1.0 encoding (what VMC runs on, field_survey 2.4): messages (address, type tags, big-endian
// int32 / float32 / padded strings) and bundles (#bundle, time tag, size-prefixed elements).
// OscWriter writes into a caller-owned fixed buffer (nothing allocated per frame); parse_osc is
// the reader for tests and receivers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace psp::live {

class OscWriter {
 public:
  OscWriter(std::uint8_t* buf, std::size_t cap) : buf_(buf), cap_(cap) {}
  void begin_bundle();  // time tag 1 = "immediately"
  /// A message inside the bundle (or alone): address, then the arguments in order.
  void begin_message(const char* address, const char* type_tags);  // tags without the ','
  void add_int(std::int32_t v);
  void add_float(float v);
  void add_string(const char* s);
  void end_message();
  std::size_t size() const { return n_; }
  bool overflow() const { return overflow_; }
  const std::uint8_t* data() const { return buf_; }
  void clear() { n_ = 0, overflow_ = false, msg_start_ = -1; }

 private:
  void put(const void* p, std::size_t k);
  void put_padded_string(const char* s);
  std::uint8_t* buf_;
  std::size_t cap_, n_ = 0;
  long msg_start_ = -1;  // offset of the element's size field inside a bundle
  bool in_bundle_ = false, overflow_ = false;
};

struct OscMessage {
  std::string address, types;  // types without the ','
  std::vector<std::variant<std::int32_t, float, std::string>> args;
};
/// A bundle (recursively) or a single message; throws psp::Error on malformed input.
std::vector<OscMessage> parse_osc(const std::uint8_t* data, std::size_t size);

}  // namespace psp::live
