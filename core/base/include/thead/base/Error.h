#pragma once
// Error policy (see CONTRIBUTING.md):
//  - bad data or failed I/O throws thead::core::DataError / IoError carrying where it happened
//    (file, line, frame) so that the top level can tell the user what to fix;
//  - algorithm outcomes are reported in result structs, not exceptions;
//  - misuse of an API (a broken precondition) is an assertion (THEAD_ASSERT).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace thead::core {

/// Where a problem was found. Every field is optional; what() prints those that are set as
/// "FILE:LINE: frame N: message".
struct ErrorContext {
  std::filesystem::path file;    ///< file being read or written
  std::optional<int> line;       ///< 1-based line number in that file
  std::optional<int64_t> frame;  ///< 0-based video frame number

  static ErrorContext inFile(std::filesystem::path f) { return {std::move(f), {}, {}}; }
  static ErrorContext atLine(std::filesystem::path f, int l) { return {std::move(f), l, {}}; }
};

/// Base of all project exceptions: a message plus the context it arose in.
class Error : public std::runtime_error {
 public:
  Error(std::string message, ErrorContext context = {});

  const std::string& message() const { return message_; }
  const ErrorContext& context() const { return context_; }

 private:
  std::string message_;
  ErrorContext context_;
};

/// Input that is malformed or inconsistent (a label file with a bad line, an unknown phone).
class DataError : public Error {
 public:
  using Error::Error;
};

/// A file that cannot be opened, read or written.
class IoError : public Error {
 public:
  using Error::Error;
};

/// Formats "FILE:LINE: frame N: message" from the parts that are set.
std::string formatError(const std::string& message, const ErrorContext& context);

[[noreturn]] void assertionFailed(const char* expr, const char* file, int line, const char* msg);

}  // namespace thead::core

/// Checks an API precondition; a failure is a programming error and aborts with a message.
#define THEAD_ASSERT(expr, msg) \
  ((expr) ? static_cast<void>(0) : ::thead::core::assertionFailed(#expr, __FILE__, __LINE__, msg))
