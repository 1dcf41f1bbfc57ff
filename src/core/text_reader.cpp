#include "core/text_reader.h"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace psp {

TextFile TextFile::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file (" + std::string(std::strerror(errno)) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  return from_string(path, ss.str());
}

TextFile TextFile::from_string(std::string name, std::string content) {
  TextFile f;
  f.name_ = std::move(name);
  f.content_ = std::move(content);
  f.split_lines();
  return f;
}

void TextFile::split_lines() {
  lines_.clear();
  const char* s = content_.data();
  const size_t n = content_.size();
  size_t start = 0;
  for (size_t i = 0; i < n; ++i) {
    if (s[i] == '\n' || s[i] == '\r') {
      lines_.emplace_back(s + start, i - start);
      if (s[i] == '\r' && i + 1 < n && s[i + 1] == '\n') ++i;
      start = i + 1;
    }
  }
  if (start < n) lines_.emplace_back(s + start, n - start);
}

void write_text_file(const std::string& path, const std::string& text) {
  // one temporary name per output: a write killed half-way leaves PATH.tmp, which the next write of
  // PATH replaces; a write that fails removes it (issue 16: temporaries were never cleaned)
  const std::string tmp = path + ".tmp";
  auto fail = [&](const char* what) {
    std::remove(tmp.c_str());
    throw Error(path + ": " + what);
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot write file");
    out << text;
    if (!out) fail("write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot replace file");
}

void split_ws(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0, n = line.size();
  auto ws = [](char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f' || c == '\r'; };
  while (i < n) {
    while (i < n && ws(line[i])) ++i;
    size_t j = i;
    while (j < n && !ws(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
}

bool parse_double(std::string_view tok, double& v) {
  if (tok.empty()) return false;
  const char* b = tok.data();
  const char* e = b + tok.size();
  if (*b == '+') ++b;  // from_chars rejects a leading '+'
  auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(v);
}

bool parse_long(std::string_view tok, long& v) {
  if (tok.empty()) return false;
  const char* b = tok.data();
  const char* e = b + tok.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

std::string to_lower(std::string_view s) {
  std::string r(s);
  for (auto& c : r) c = char(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

std::string printable(std::string_view tok) {
  std::string s;
  for (char c : tok.substr(0, 40)) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127)
      s += c;
    else
      s += "\\x" + std::string(1, "0123456789abcdef"[u >> 4]) + "0123456789abcdef"[u & 15];
  }
  if (tok.size() > 40) s += "...";
  return "'" + s + "'";
}

TokenStream::TokenStream(const TextFile& file, int first_line)
    : file_(file), cur_line_(first_line - 1) {}

bool TokenStream::fill() {
  while (pos_ >= toks_.size()) {
    if (cur_line_ + 1 >= file_.n_lines()) return false;
    ++cur_line_;
    split_ws(file_.line(cur_line_), toks_);
    pos_ = 0;
  }
  return true;
}

bool TokenStream::more() { return fill(); }

std::string_view TokenStream::peek() { return fill() ? toks_[pos_] : std::string_view(); }

std::string_view TokenStream::next(const char* what) {
  if (!fill()) {
    line_no_ = file_.n_lines();
    fail(what, "unexpected end of file");
  }
  line_no_ = cur_line_ + 1;
  return toks_[pos_++];
}

double TokenStream::number(const char* what) {
  const std::string_view t = next(what);
  double v = 0;
  if (!parse_double(t, v)) fail(what, "expected a finite number, got " + printable(t));
  return v;
}

void TokenStream::fail(const std::string& field, const std::string& problem) const {
  throw ParseError(file_.name(), line_no_, field, problem);
}

}  // namespace psp
