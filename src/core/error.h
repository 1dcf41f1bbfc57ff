// The error policy (docs/architecture.md, "Errors"):
// (a) bad input at a boundary (files, CLI, network) throws psp::Error or a subclass whose message
//     names the file, the line and the field, "expected X, got Y";
// (b) internal invariants are assert();
// (c) numerical trouble in the per-frame loop never throws: fall back, count it, go on.
#pragma once

#include <stdexcept>
#include <string>

namespace psp {

/// Root of every error PSP throws for bad input or configuration.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file that cannot be parsed: "FILE:LINE: FIELD: problem".
class ParseError : public Error {
 public:
  ParseError(const std::string& file, long line, const std::string& field,
             const std::string& problem)
      : Error(format(file, line, field, problem)), file_(file), line_(line) {}
  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  static std::string format(const std::string& file, long line, const std::string& field,
                            const std::string& problem) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    s += ": ";
    if (!field.empty()) s += field + ": ";
    return s + problem;
  }
  std::string file_;
  long line_ = 0;
};

}  // namespace psp
