#pragma once
// Status and Result<T>: runtime failures (bad input, files, transport) that the caller must look at.

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "scrollgrid/base/check.h"

namespace scrollgrid {

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  static Status ok() { return Status(); }
  static Status invalid(std::string message) { return Status(std::move(message)); }

  bool isOk() const { return !message_.has_value(); }
  explicit operator bool() const { return isOk(); }
  // The reason, empty when ok.
  const std::string& message() const {
    static const std::string kEmpty;
    return message_ ? *message_ : kEmpty;
  }

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit on purpose
  Result(Status error) : v_(std::move(error)) {  // NOLINT: implicit on purpose
    SCROLLGRID_CHECK(!std::get<Status>(v_).isOk(), "Result built from an ok Status");
  }
  bool isOk() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return isOk(); }
  const Status& status() const {
    static const Status kOk;
    return isOk() ? kOk : std::get<Status>(v_);
  }
  T& value() & {
    SCROLLGRID_CHECK(isOk(), status().message().c_str());
    return std::get<T>(v_);
  }
  const T& value() const& {
    SCROLLGRID_CHECK(isOk(), status().message().c_str());
    return std::get<T>(v_);
  }
  T&& value() && {
    SCROLLGRID_CHECK(isOk(), status().message().c_str());
    return std::get<T>(std::move(v_));
  }

 private:
  std::variant<T, Status> v_;
};

}  // namespace scrollgrid
