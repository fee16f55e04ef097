#pragma once
// Cursors over a scan file held in memory, shared by the format readers (internal to mesh/):
// every read is bounds-checked and every failure is a DataError naming the file and the line
// (text) or the byte (binary).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/mesh/ScanIo.h"

namespace thead::mesh::detail {

/// What a format reader is given: the bytes, the name for errors, the options, progress.
struct ScanSource {
  std::string_view bytes;
  std::filesystem::path name;
  const ScanReadOptions* options = nullptr;
  core::ProgressSink* progress = nullptr;

  [[noreturn]] void failAtLine(const std::string& what, int line) const {
    throw core::DataError(what, core::ErrorContext::atLine(name, line));
  }
  [[noreturn]] void failAtByte(const std::string& what, size_t byte) const {
    throw core::DataError(what + " (at byte " + std::to_string(byte) + ")", core::ErrorContext::inFile(name));
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw core::DataError(what, core::ErrorContext::inFile(name));
  }
  /// Reports fraction of the file read, every 65536 calls.
  void tick(size_t position, size_t& counter) const {
    if (progress && (++counter & 0xFFFF) == 0)
      progress->report(bytes.empty() ? 1.0 : double(position) / double(bytes.size()), "reading the scan");
  }
  /// Checks a count read from a header: at most maxPoints, and no more entries than the bytes
  /// left could hold at minBytes each (so that a damaged count cannot exhaust memory).
  void checkCount(int64_t count, size_t minBytes, size_t bytesLeft, const std::string& what, int line) const;
};

/// A cursor over text: lines and whitespace-separated tokens, counting lines.
class TextCursor {
 public:
  TextCursor(const ScanSource& source, size_t start = 0, int line = 1)
      : src_(source), pos_(start), line_(line), last_(line) {}

  /// The next line (without its end of line); false at the end of the file.
  bool nextLine(std::string_view& line);
  /// The next token, crossing lines; false at the end. Skips from commentChar to the end of a
  /// line when commentChar is set.
  bool nextToken(std::string_view& token, char commentChar = 0);
  /// The next token, which must exist: what names the thing expected, for the error.
  std::string_view token(const char* what, char commentChar = 0);
  /// Reads a finite number as the next token.
  double number(const char* what, char commentChar = 0) { return parseNumber(token(what, commentChar), what); }
  /// Reads an integer as the next token.
  int64_t integer(const char* what, char commentChar = 0) { return parseInteger(token(what, commentChar), what); }

  double parseNumber(std::string_view t, const char* what) const;
  int64_t parseInteger(std::string_view t, const char* what) const;

  /// The line of the last line or token read (1-based).
  int line() const { return last_; }
  /// Moves to byte p (after a binary block); line numbers are not kept across it.
  void seek(size_t p) { pos_ = std::min(p, src_.bytes.size()); }
  /// Moves past the end of the current line.
  void skipLine() {
    std::string_view l;
    nextLine(l);
  }
  size_t position() const { return pos_; }
  const ScanSource& source() const { return src_; }
  [[noreturn]] void fail(const std::string& what) const { src_.failAtLine(what, last_); }
  void tick() { src_.tick(pos_, ticks_); }

 private:
  const ScanSource& src_;
  size_t pos_ = 0;
  int line_ = 1;  ///< the line at pos_
  int last_ = 1;  ///< the line of the last line or token read
  size_t ticks_ = 0;
};

/// A cursor over binary data of either endianness.
class BinaryCursor {
 public:
  BinaryCursor(const ScanSource& source, size_t start, bool bigEndian) : src_(source), pos_(start), big_(bigEndian) {}

  void need(size_t n, const char* what) const {
    if (n > src_.bytes.size() - pos_)
      src_.failAtByte(std::string("the file ends inside ") + what + " (truncated?)", pos_);
  }
  template <typename T>
  T read(const char* what) {
    need(sizeof(T), what);
    unsigned char b[sizeof(T)];
    std::memcpy(b, src_.bytes.data() + pos_, sizeof(T));
    if (big_ != hostIsBig())
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    T v;
    std::memcpy(&v, b, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void skip(size_t n, const char* what) {
    need(n, what);
    pos_ += n;
  }
  size_t position() const { return pos_; }
  size_t left() const { return src_.bytes.size() - pos_; }
  [[noreturn]] void fail(const std::string& what) const { src_.failAtByte(what, pos_); }
  void tick() { src_.tick(pos_, ticks_); }

  static bool hostIsBig() {
    const uint16_t one = 1;
    unsigned char c;
    std::memcpy(&c, &one, 1);
    return c == 0;
  }

 private:
  const ScanSource& src_;
  size_t pos_;
  bool big_;
  size_t ticks_ = 0;
};

/// Splits a line into tokens at spaces and tabs (PLY, OBJ, OFF, PCD), and also at commas and
/// semicolons when lists is set (point lists written by spreadsheets).
void splitFields(std::string_view line, std::vector<std::string_view>& out, bool lists = false);
/// Lower-case ASCII copy.
std::string lower(std::string_view s);
/// A number read from a file as text for a message (any double, also one no integer can hold).
std::string numberText(double v);
/// A colour channel (0-255, rounded, clamped).
inline uint8_t toByte(double v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0))); }
/// Whether a number is finite; the readers refuse NaN and infinite coordinates.
inline bool finite3(double x, double y, double z) { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }

/// The format readers (one file each). Each fills scan and returns the format's name.
std::string readPly(const ScanSource& src, Scan& scan);
std::string readObj(const ScanSource& src, Scan& scan);
std::string readOff(const ScanSource& src, Scan& scan);
std::string readStl(const ScanSource& src, Scan& scan);
std::string readPcd(const ScanSource& src, Scan& scan, size_t& dropped);
std::string readXyz(const ScanSource& src, Scan& scan);
std::string readVtk(const ScanSource& src, Scan& scan);

/// Fan-triangulates polygon corners (three or more) into scan.triangles; corners must already
/// be checked against the point count.
void addPolygon(Scan& scan, const uint32_t* corners, size_t n);

}  // namespace thead::mesh::detail
