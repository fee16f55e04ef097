#include "thead/base/Error.h"

#include <cstdio>
#include <cstdlib>

namespace thead::core {

std::string formatError(const std::string& message, const ErrorContext& context) {
  std::string out;
  if (!context.file.empty()) {
    out += context.file.string();
    if (context.line) out += ":" + std::to_string(*context.line);
    out += ": ";
  }
  if (context.frame) out += "frame " + std::to_string(*context.frame) + ": ";
  out += message;
  return out;
}

Error::Error(std::string message, ErrorContext context)
    : std::runtime_error(formatError(message, context)), message_(std::move(message)), context_(std::move(context)) {}

void assertionFailed(const char* expr, const char* file, int line, const char* msg) {
  std::fprintf(stderr, "%s:%d: assertion failed: %s (%s)\n", file, line, expr, msg);
  std::abort();
}

}  // namespace thead::core
