// Reading text files at the boundary: whole-file load, lines (LF, CRLF or CR), whitespace tokens
// with line numbers, and strict number parsing. Bytes are kept as they are (Latin-1 is fine).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace psp {

class TextFile {
 public:
  /// Reads a file; throws psp::Error naming the file if it cannot be read.
  static TextFile load(const std::string& path);
  /// Wraps text already in memory (name used in messages).
  static TextFile from_string(std::string name, std::string content);

  const std::string& name() const { return name_; }
  int n_lines() const { return int(lines_.size()); }
  /// Line i (0-based) without its end-of-line characters.
  std::string_view line(int i) const { return lines_[size_t(i)]; }
  size_t size_bytes() const { return content_.size(); }
  const std::string& content() const { return content_; }

 private:
  void split_lines();
  std::string name_, content_;
  std::vector<std::string_view> lines_;
};

/// Writes a whole file: to PATH.tmp first, then renamed, so an existing file is replaced only by
/// a complete one. Throws psp::Error naming the file.
void write_text_file(const std::string& path, const std::string& text);

/// Splits on spaces, tabs and other ASCII whitespace; appends to out (cleared first).
void split_ws(std::string_view line, std::vector<std::string_view>& out);
/// Parses a finite double (the whole token); false on garbage, NaN or infinity.
bool parse_double(std::string_view tok, double& v);
/// Parses a whole-token integer; false on garbage or overflow.
bool parse_long(std::string_view tok, long& v);
/// ASCII lower case (names, extensions, keywords; bytes above 127 untouched).
std::string to_lower(std::string_view s);
/// A token shortened and made printable for error messages.
std::string printable(std::string_view tok);

/// A stream of whitespace tokens over lines, remembering each token's line (1-based).
class TokenStream {
 public:
  TokenStream(const TextFile& file, int first_line = 0);
  /// True if a token is available.
  bool more();
  /// The next token (throws ParseError "unexpected end of file" if none).
  std::string_view next(const char* what);
  /// Peek at the next token without consuming it ("" at the end).
  std::string_view peek();
  /// Line (1-based) of the last token returned (or of the position, at the end).
  long line() const { return line_no_; }
  /// Index (0-based) of the line after the one holding the last token.
  int next_line_index() const { return cur_line_ + 1; }
  /// Next token parsed as a finite number.
  double number(const char* what);
  /// Throws a ParseError at the current line.
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const;

 private:
  bool fill();
  const TextFile& file_;
  int cur_line_ = -1;
  size_t pos_ = 0;
  long line_no_ = 0;
  std::vector<std::string_view> toks_;
};

}  // namespace psp
