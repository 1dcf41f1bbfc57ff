// One CSV field as RFC 4180 writes it: quoted (its quotes doubled) when it holds a comma, a quote
// or a line break, else as it is. Method names such as "psp [true velocity,contact]" need it.
#pragma once

#include <string>

namespace psp::io {

inline std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace psp::io
