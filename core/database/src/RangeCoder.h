#pragma once
// Internal: the entropy coder of the catalog's blocks. A binary range coder with adaptive bit
// probabilities (LZMA's: 11-bit probabilities moved a 32nd of the way at each bit), and integers
// on it as Elias-gamma codes: the bit length in unary, each unary bit with its own adaptive
// probability, the bit below the top adaptive too, the rest as plain bits. Each kind of number
// (a column, a coefficient) has its own IntModel, so that it costs about its own entropy.

#include <algorithm>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "BlockCoding.h"

namespace thead::core::catalog {

inline constexpr int kProbBits = 11, kProbMove = 5;
inline constexpr uint16_t kProbHalf = 1 << (kProbBits - 1);
inline constexpr uint32_t kRangeTop = 1u << 24;
inline constexpr uint64_t kMaxCoded = uint64_t(1) << 62;  ///< the numbers an IntModel codes: below

/// The adaptive probabilities of one kind of number.
struct IntModel {
  std::array<uint16_t, 64> length;  ///< P(another unary bit) at each bit length
  std::array<uint16_t, 64> second;  ///< P(a 0 below the top bit) at each bit length
  IntModel() { length.fill(kProbHalf), second.fill(kProbHalf); }
};

class RangeEncoder {
 public:
  void bit(uint16_t& prob, unsigned b) {
    const uint32_t bound = (range_ >> kProbBits) * prob;
    if (!b) {
      range_ = bound;
      prob = static_cast<uint16_t>(prob + (((1u << kProbBits) - prob) >> kProbMove));
    } else {
      low_ += bound;
      range_ -= bound;
      prob = static_cast<uint16_t>(prob - (prob >> kProbMove));
    }
    while (range_ < kRangeTop) range_ <<= 8, shiftLow();
  }
  /// n plain bits of v (n <= 32), the highest first.
  void plain(uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((v >> i) & 1) low_ += range_;
      while (range_ < kRangeTop) range_ <<= 8, shiftLow();
    }
  }
  /// 0 <= v < 2^62 (std::logic_error else), as v + 1's Elias-gamma code.
  void uint(IntModel& m, uint64_t v) {
    if (v >= kMaxCoded) throw std::logic_error("RangeEncoder: a number of 62 bits or more");
    const uint64_t x = v + 1;
    const int n = 63 - __builtin_clzll(x);
    for (int k = 0; k < n; ++k) bit(m.length[k], 1);
    bit(m.length[n], 0);
    if (n == 0) return;
    bit(m.second[n], (x >> (n - 1)) & 1);
    for (int i = n - 2; i >= 0; i -= 32) {
      const int take = std::min(i + 1, 32);
      plain((x >> (i + 1 - take)) & ((uint64_t(1) << take) - 1), take);
    }
  }
  void sint(IntModel& m, int64_t v) { uint(m, (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63)); }
  /// The coded bytes; the encoder is done with.
  std::string finish() {
    for (int i = 0; i < 5; ++i) shiftLow();
    return std::move(out_);
  }

 private:
  void shiftLow() {
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const auto carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_.push_back(static_cast<char>(static_cast<uint8_t>(temp + carry)));
        temp = 0xFF;
      } while (--cacheSize_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++cacheSize_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cacheSize_ = 1;
  std::string out_;
};

/// Reads what RangeEncoder wrote from a block's bytes; a code that runs past them (more than the
/// encoder's five closing bytes) or a number longer than 63 bits is a damaged block.
class RangeDecoder {
 public:
  explicit RangeDecoder(BlockReader& r) : r_(r) {
    if (next() != 0) r_.damaged("its coded rows do not start as coded rows do");
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
  }
  unsigned bit(uint16_t& prob) {
    const uint32_t bound = (range_ >> kProbBits) * prob;
    unsigned b;
    if (code_ < bound) {
      range_ = bound;
      prob = static_cast<uint16_t>(prob + (((1u << kProbBits) - prob) >> kProbMove));
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      prob = static_cast<uint16_t>(prob - (prob >> kProbMove));
      b = 1;
    }
    while (range_ < kRangeTop) range_ <<= 8, code_ = (code_ << 8) | next();
    return b;
  }
  uint64_t plain(int n) {
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) {
      range_ >>= 1;
      const unsigned b = code_ >= range_ ? 1 : 0;
      if (b) code_ -= range_;
      v = (v << 1) | b;
      while (range_ < kRangeTop) range_ <<= 8, code_ = (code_ << 8) | next();
    }
    return v;
  }
  uint64_t uint(IntModel& m) {
    int n = 0;
    while (bit(m.length[n]))
      if (++n > 62) r_.damaged("a coded number of more than 62 bits");
    if (n == 0) return 0;
    uint64_t x = 2 | bit(m.second[n]);
    for (int i = n - 2; i >= 0; i -= 32) {
      const int take = std::min(i + 1, 32);
      x = (x << take) | plain(take);
    }
    return x - 1;
  }
  int64_t sint(IntModel& m) {
    const uint64_t u = uint(m);
    return static_cast<int64_t>(u >> 1) ^ -static_cast<int64_t>(u & 1);
  }
  /// Checks that the code ended where its bytes do (the encoder's closing bytes read, none left).
  void finish() {
    if (r_.p != r_.end || over_ > 0) r_.damaged("its coded rows end elsewhere than its bytes");
  }

 private:
  uint32_t next() {
    if (r_.p < r_.end) return *r_.p++;
    if (++over_ > 4) r_.damaged("its coded rows run past its end");
    return 0;
  }
  BlockReader& r_;
  uint32_t range_ = 0xFFFFFFFFu, code_ = 0;
  int over_ = 0;
};

}  // namespace thead::core::catalog
