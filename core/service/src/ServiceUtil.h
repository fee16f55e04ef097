#pragma once
// Small helpers the service's sources share: a whole file's bytes, a stable hash, XML escaping.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "thead/base/Error.h"

namespace thead::core::service_util {

/// A file's bytes. Throws IoError.
inline std::string readWhole(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError("cannot read " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// 64-bit FNV-1a of bytes as hex, its first `digits` (1-16) digits: stable across runs and machines.
inline std::string fnv64Hex(std::string_view bytes, size_t digits = 16) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return std::string(buf).substr(0, digits);
}

/// & < > escaped (and " when quotes: for attribute values), for XML, HTML and WebVTT text.
inline std::string escapedXml(std::string_view s, bool quotes = true) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"' && quotes)
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

}  // namespace thead::core::service_util
