// Params validation that names the offending field (issue 17): each rule is written as the
// condition that must hold (so NaN fails it), the first one broken becomes the message.
//   FieldCheck c(error);
//   c.need(dt > 0 && dt < 0.1, "dt", dt, "in (0, 0.1) s").need(mu > 0, "mu", mu, "> 0");
//   return c.ok();
#pragma once

#include <fmt/format.h>

#include <string>

namespace psp {

class FieldCheck {
 public:
  explicit FieldCheck(std::string* error) : error_(error) {}
  /// Records "<name> = <value>: must be <rule>" if `ok` is false and nothing failed before.
  FieldCheck& need(bool ok, const char* name, double value, const char* rule) {
    if (!ok && ok_) {
      ok_ = false;
      if (error_) *error_ = fmt::format("{} = {:g}: must be {}", name, value, rule);
    }
    return *this;
  }
  bool ok() const { return ok_; }

 private:
  std::string* error_;
  bool ok_ = true;
};

}  // namespace psp
