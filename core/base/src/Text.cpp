#include "thead/base/Text.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

#include "thead/base/Error.h"

namespace thead::core {
namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

std::u16string bytesToUtf16(std::string_view bytes, bool bigEndian) {
  std::u16string out;
  out.reserve(bytes.size() / 2);
  for (size_t i = 0; i + 1 < bytes.size(); i += 2) {
    auto b0 = static_cast<unsigned char>(bytes[i]);
    auto b1 = static_cast<unsigned char>(bytes[i + 1]);
    out.push_back(static_cast<char16_t>(bigEndian ? (b0 << 8 | b1) : (b1 << 8 | b0)));
  }
  return out;
}

}  // namespace

bool isValidUtf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    auto c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xE0) == 0xC0) {
      extra = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3;
      cp = c & 0x07;
    } else
      return false;
    if (i + extra >= s.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    if ((extra == 1 && cp < 0x80) || (extra == 2 && cp < 0x800) || (extra == 3 && cp < 0x10000) || cp > 0x10FFFF ||
        (cp >= 0xD800 && cp <= 0xDFFF))
      return false;
    i += extra + 1;
  }
  return true;
}

std::u16string utf8ToUtf16(std::string_view s) {
  if (!isValidUtf8(s)) throw DataError("text is not valid UTF-8");
  std::u16string out;
  out.reserve(s.size());
  size_t i = 0;
  while (i < s.size()) {
    auto c = static_cast<unsigned char>(s[i]);
    uint32_t cp;
    int len;
    if (c < 0x80) {
      cp = c;
      len = 1;
    } else if ((c & 0xE0) == 0xC0) {
      cp = c & 0x1F;
      len = 2;
    } else if ((c & 0xF0) == 0xE0) {
      cp = c & 0x0F;
      len = 3;
    } else {
      cp = c & 0x07;
      len = 4;
    }
    for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    i += len;
    if (cp >= 0x10000) {
      cp -= 0x10000;
      out.push_back(static_cast<char16_t>(0xD800 + (cp >> 10)));
      out.push_back(static_cast<char16_t>(0xDC00 + (cp & 0x3FF)));
    } else {
      out.push_back(static_cast<char16_t>(cp));
    }
  }
  return out;
}

std::string utf16ToUtf8(std::u16string_view s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    uint32_t cp = s[i];
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (i + 1 >= s.size() || s[i + 1] < 0xDC00 || s[i + 1] > 0xDFFF)
        throw DataError("text is not valid UTF-16 (unpaired surrogate)");
      cp = 0x10000 + ((cp - 0xD800) << 10) + (s[i + 1] - 0xDC00);
      ++i;
    } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
      throw DataError("text is not valid UTF-16 (unpaired surrogate)");
    }
    if (cp < 0x80) {
      out.push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }
  return out;
}

DecodedText readTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open file for reading", ErrorContext::inFile(path));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw IoError("error while reading file", ErrorContext::inFile(path));
  std::string bytes = buffer.str();

  DecodedText out;
  auto u = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  try {
    if (bytes.size() >= 2 && u(0) == 0xFF && u(1) == 0xFE) {
      if (bytes.size() % 2 != 0) throw DataError("UTF-16 file has an odd number of bytes");
      out.utf8 = utf16ToUtf8(bytesToUtf16(std::string_view(bytes).substr(2), false));
      out.encoding = TextEncoding::Utf16LE;
    } else if (bytes.size() >= 2 && u(0) == 0xFE && u(1) == 0xFF) {
      if (bytes.size() % 2 != 0) throw DataError("UTF-16 file has an odd number of bytes");
      out.utf8 = utf16ToUtf8(bytesToUtf16(std::string_view(bytes).substr(2), true));
      out.encoding = TextEncoding::Utf16BE;
    } else if (bytes.size() >= 3 && u(0) == 0xEF && u(1) == 0xBB && u(2) == 0xBF) {
      out.utf8 = bytes.substr(3);
      out.encoding = TextEncoding::Utf8WithBom;
    } else if (bytes.size() >= 4 && bytes.size() % 2 == 0 && u(0) != 0 && u(1) == 0 && u(2) != 0 && u(3) == 0) {
      out.utf8 = utf16ToUtf8(bytesToUtf16(bytes, false));
      out.encoding = TextEncoding::Utf16LE;
    } else if (bytes.size() >= 4 && bytes.size() % 2 == 0 && u(0) == 0 && u(1) != 0 && u(2) == 0 && u(3) != 0) {
      out.utf8 = utf16ToUtf8(bytesToUtf16(bytes, true));
      out.encoding = TextEncoding::Utf16BE;
    } else {
      out.utf8 = std::move(bytes);
      out.encoding = TextEncoding::Utf8;
    }
  } catch (const DataError& e) {
    throw DataError(e.message(), ErrorContext::inFile(path));
  }
  if (!isValidUtf8(out.utf8))
    throw DataError("file is neither UTF-8 nor UTF-16 text (save it as UTF-8)", ErrorContext::inFile(path));
  return out;
}

void writeTextFile(const std::filesystem::path& path, std::string_view utf8, TextEncoding encoding) {
  std::string bytes;
  switch (encoding) {
    case TextEncoding::Utf8:
      bytes.assign(utf8);
      break;
    case TextEncoding::Utf8WithBom:
      bytes = "\xEF\xBB\xBF" + std::string(utf8);
      break;
    case TextEncoding::Utf16LE:
    case TextEncoding::Utf16BE: {
      bool be = encoding == TextEncoding::Utf16BE;
      std::u16string units = utf8ToUtf16(utf8);
      bytes.reserve(2 + units.size() * 2);
      bytes += be ? "\xFE\xFF" : "\xFF\xFE";
      for (char16_t c : units) {
        char hi = static_cast<char>(c >> 8), lo = static_cast<char>(c & 0xFF);
        bytes.push_back(be ? hi : lo);
        bytes.push_back(be ? lo : hi);
      }
      break;
    }
  }
  std::filesystem::path tmp = path;
  tmp += ".tmp-thead";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot open file for writing", ErrorContext::inFile(path));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw IoError("error while writing file (disk full?)", ErrorContext::inFile(path));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot replace file: " + ec.message(), ErrorContext::inFile(path));
  }
}

std::vector<std::string_view> splitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t nl = text.find('\n', start);
    size_t end = nl == std::string_view::npos ? text.size() : nl;
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
  return lines;
}

std::vector<std::string_view> splitWhitespace(std::string_view text) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && isSpace(text[i])) ++i;
    size_t j = i;
    while (j < text.size() && !isSpace(text[j])) ++j;
    if (j > i) out.push_back(text.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<std::string_view> splitOn(std::string_view text, char separator) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    size_t p = text.find(separator, start);
    if (p == std::string_view::npos) {
      out.push_back(text.substr(start));
      return out;
    }
    out.push_back(text.substr(start, p - start));
    start = p + 1;
  }
}

std::string_view trim(std::string_view text) {
  size_t b = 0, e = text.size();
  while (b < e && isSpace(text[b])) ++b;
  while (e > b && isSpace(text[e - 1])) --e;
  return text.substr(b, e - b);
}

std::vector<std::string> sentenceLines(std::string_view text) {
  std::vector<std::string> out;
  for (std::string_view line : splitLines(text))
    if (std::string_view t = trim(line); !t.empty() && t[0] != '#') out.emplace_back(t);
  return out;
}

std::string toLowerAscii(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::optional<double> parseDouble(std::string_view text) {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  double v = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int64_t> parseInt(std::string_view text) {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  int64_t v = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size()) return std::nullopt;
  return v;
}

std::string formatShortest(double value) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return std::to_string(value);
  std::string s(buf, p);
  return s == "-0" ? "0" : s;
}

std::string formatSeconds(double seconds) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", seconds);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

}  // namespace thead::core
