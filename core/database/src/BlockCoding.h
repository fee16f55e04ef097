#pragma once
// Internal: the byte coding the catalog's binary columns share (SampleBlocks, FrameBlocks):
// variable-length integers (7 bits a byte, low first), zigzag for signed ones, little-endian
// floats and 16-bit words; a reader that names the block it reads when the bytes run out.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "thead/base/Error.h"

namespace thead::core::catalog {

/// Frame ids and sample ordinals are SQLite rowids of a model: at most 2^53 keeps every sum of
/// two of them, and their conversion to double, exact.
inline constexpr int64_t kMaxId = int64_t(1) << 53;

struct BlockWriter {
  std::string out;
  void byte(uint8_t b) { out.push_back(static_cast<char>(b)); }
  void varint(uint64_t v) {
    while (v >= 0x80) byte(static_cast<uint8_t>(v | 0x80)), v >>= 7;
    byte(static_cast<uint8_t>(v));
  }
  void signedVarint(int64_t v) { varint((static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63)); }
  void f32(float v) {
    char b[4];
    std::memcpy(b, &v, 4);
    out.append(b, 4);
  }
  void u16(uint16_t v) { byte(static_cast<uint8_t>(v)), byte(static_cast<uint8_t>(v >> 8)); }
};

struct BlockReader {
  const uint8_t* p;
  const uint8_t* end;
  const std::filesystem::path& catalog;
  const std::string& what;
  [[noreturn]] void damaged(const std::string& why) const {
    throw DataError("the catalog's " + what + " is damaged (" + why + ")", ErrorContext::inFile(catalog));
  }
  uint8_t byte() {
    if (p >= end) damaged("shorter than its rows");
    return *p++;
  }
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const uint8_t b = byte();
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    damaged("a number of more than 64 bits");
  }
  int64_t signedVarint() {
    const uint64_t u = varint();
    return static_cast<int64_t>(u >> 1) ^ -static_cast<int64_t>(u & 1);
  }
  float f32() {
    if (end - p < 4) damaged("shorter than its header");
    float v;
    std::memcpy(&v, p, 4);
    p += 4;
    return v;
  }
  uint16_t u16() {
    const uint16_t lo = byte();
    return static_cast<uint16_t>(lo | (byte() << 8));
  }
  const uint8_t* take(size_t n) {
    if (static_cast<size_t>(end - p) < n) damaged("shorter than its rows");
    const uint8_t* at = p;
    p += n;
    return at;
  }
};

}  // namespace thead::core::catalog
