// Praat TextGrid, long and short text formats.
//
// Praat reads both layouts with one free-format reader: it takes the numbers, "strings" and
// <flags> in order and skips the labels between them ("xmin =", "item [1]:"). We do the same,
// so hand-edited files with other spacing read as Praat reads them. Strings escape a quote by
// doubling it and may span lines.

#include <cmath>
#include <cstdio>
#include <variant>

#include "Formats.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core::detail {
namespace {

struct Token {
  enum Kind { Number, String, Flag } kind;
  double number = 0;
  std::string text;
  int line = 0;
};

class Tokenizer {
 public:
  Tokenizer(std::string_view s, const std::filesystem::path& path) : s_(s), path_(path) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
        continue;
      }
      if (c == '"') {
        out.push_back(readString());
        continue;
      }
      if (c == '<') {
        size_t e = s_.find('>', pos_);
        if (e == std::string_view::npos) fail("unterminated <flag>");
        out.push_back({Token::Flag, 0, std::string(s_.substr(pos_ + 1, e - pos_ - 1)), line_});
        pos_ = e + 1;
        continue;
      }
      if (c == '[') {  // "item [1]:", "intervals [3]:" are labels, not values
        size_t e = s_.find(']', pos_);
        if (e == std::string_view::npos) fail("unterminated [index]");
        pos_ = e + 1;
        continue;
      }
      if (c == '!') {  // comment to end of line
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
        continue;
      }
      if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') {
        size_t e = pos_;
        while (e < s_.size() && !isDelimiter(s_[e])) ++e;
        auto v = parseDouble(s_.substr(pos_, e - pos_));
        if (v) out.push_back({Token::Number, *v, {}, line_});
        pos_ = e;
        continue;
      }
      ++pos_;  // label text, '=', ':' and whitespace are skipped
      if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        while (pos_ < s_.size() && !isDelimiter(s_[pos_]) && s_[pos_] != '"') ++pos_;
      }
    }
    return out;
  }

 private:
  static bool isDelimiter(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '['; }

  Token readString() {
    int startLine = line_;
    std::string text;
    ++pos_;
    while (true) {
      if (pos_ >= s_.size()) fail("a quoted string that starts here never ends", startLine);
      char c = s_[pos_++];
      if (c == '"') {
        if (pos_ < s_.size() && s_[pos_] == '"') {
          text.push_back('"');
          ++pos_;
          continue;
        }
        break;
      }
      if (c == '\n') ++line_;
      text.push_back(c);
    }
    return {Token::String, 0, std::move(text), startLine};
  }

  [[noreturn]] void fail(const std::string& what, int line = 0) const {
    throw DataError("TextGrid: " + what, ErrorContext::atLine(path_, line ? line : line_));
  }

  std::string_view s_;
  const std::filesystem::path& path_;
  size_t pos_ = 0;
  int line_ = 1;
};

class Reader {
 public:
  Reader(std::vector<Token> tokens, const std::filesystem::path& path) : t_(std::move(tokens)), path_(path) {}

  double number(const char* what) {
    const Token& tk = next(what);
    if (tk.kind != Token::Number) fail(std::string("expected a number for ") + what, tk.line);
    return tk.number;
  }
  std::string string(const char* what) {
    const Token& tk = next(what);
    if (tk.kind != Token::String) fail(std::string("expected a quoted string for ") + what, tk.line);
    return tk.text;
  }
  int count(const char* what) {
    int line = peekLine();
    double v = number(what);
    if (v < 0 || v != std::floor(v) || v > 1e8) fail(std::string("bad count for ") + what, line);
    return static_cast<int>(v);
  }
  bool flag() {
    if (i_ < t_.size() && t_[i_].kind == Token::Flag) {
      bool exists = t_[i_].text == "exists";
      ++i_;
      return exists;
    }
    return true;
  }
  int peekLine() const { return i_ < t_.size() ? t_[i_].line : (t_.empty() ? 1 : t_.back().line); }
  [[noreturn]] void fail(const std::string& what, int line) const {
    throw DataError("TextGrid: " + what, ErrorContext::atLine(path_, line));
  }

 private:
  const Token& next(const char* what) {
    if (i_ >= t_.size()) fail(std::string("file ends where ") + what + " was expected", peekLine());
    return t_[i_++];
  }
  std::vector<Token> t_;
  const std::filesystem::path& path_;
  size_t i_ = 0;
};

std::string quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"')
      out += "\"\"";
    else
      out.push_back(c);
  }
  out.push_back('"');
  return out;
}

std::string num(double v) { return formatShortest(v); }

/// The intervals of a tier with gaps filled by empty intervals, covering [xmin, xmax].
std::vector<LabelInterval> filledIntervals(const Tier& tier, TimeRange extent) {
  std::vector<LabelInterval> out;
  Seconds t = extent.begin;
  for (const auto& iv : tier.intervals) {
    if (iv.range.begin > t + Seconds(1e-9)) out.push_back({{t, iv.range.begin}, ""});
    out.push_back(iv);
    t = iv.range.end;
  }
  if (extent.end > t + Seconds(1e-9) || out.empty()) out.push_back({{t, std::max(t, extent.end)}, ""});
  return out;
}

}  // namespace

bool looksLikeShortTextGrid(std::string_view utf8) { return utf8.find("xmin") == std::string_view::npos; }

LabelTimeline parseTextGrid(std::string_view utf8, const std::filesystem::path& path) {
  Reader r(Tokenizer(utf8, path).run(), path);
  int line = r.peekLine();
  if (r.string("the file type") != "ooTextFile")
    r.fail("not a Praat text file (File type must be \"ooTextFile\")", line);
  line = r.peekLine();
  std::string cls = r.string("the object class");
  if (cls != "TextGrid") r.fail("object class is \"" + cls + "\", expected \"TextGrid\"", line);

  LabelTimeline tl;
  tl.extent.begin = Seconds(r.number("xmin"));
  tl.extent.end = Seconds(r.number("xmax"));
  if (!tl.extent.valid()) r.fail("xmax is smaller than xmin", line);
  if (!r.flag()) return tl;  // <absent>: no tiers
  int ntiers = r.count("the number of tiers");
  for (int k = 0; k < ntiers; ++k) {
    int tierLine = r.peekLine();
    std::string tclass = r.string("the tier class");
    Tier tier;
    tier.name = r.string("the tier name");
    double txmin = r.number("the tier's xmin");
    double txmax = r.number("the tier's xmax");
    (void)txmin;
    (void)txmax;
    int n = r.count("the number of items in the tier");
    if (tclass == "IntervalTier") {
      tier.kind = TierKind::Interval;
      double lastEnd = -1e300;
      for (int i = 0; i < n; ++i) {
        int ivLine = r.peekLine();
        double b = r.number("an interval's xmin");
        double e = r.number("an interval's xmax");
        std::string text = r.string("an interval's text");
        if (e < b) r.fail("interval ends before it starts", ivLine);
        if (b < lastEnd - 1e-9) r.fail("interval overlaps the one before it", ivLine);
        lastEnd = e;
        if (trim(text).empty()) continue;  // empty intervals are gaps in our model
        tier.intervals.push_back({{Seconds(b), Seconds(e)}, std::move(text)});
      }
    } else if (tclass == "TextTier") {
      tier.kind = TierKind::Point;
      double last = -1e300;
      for (int i = 0; i < n; ++i) {
        int pLine = r.peekLine();
        double t = r.number("a point's time");
        std::string mark = r.string("a point's mark");
        if (t < last) r.fail("point is earlier than the one before it", pLine);
        last = t;
        tier.points.push_back({Seconds(t), std::move(mark)});
      }
    } else {
      r.fail("unknown tier class \"" + tclass + "\" (expected IntervalTier or TextTier)", tierLine);
    }
    tl.tiers.push_back(std::move(tier));
  }
  return tl;
}

std::string formatTextGrid(const LabelTimeline& tl, bool shortFormat) {
  std::string o;
  auto line = [&](const std::string& s) {
    o += s;
    o += '\n';
  };
  line("File type = \"ooTextFile\"");
  line("Object class = \"TextGrid\"");
  line("");
  std::string xmin = num(tl.extent.begin.count()), xmax = num(tl.extent.end.count());
  if (shortFormat) {
    line(xmin);
    line(xmax);
    line(tl.tiers.empty() ? "<absent>" : "<exists>");
    if (tl.tiers.empty()) return o;
    line(std::to_string(tl.tiers.size()));
    for (const auto& tier : tl.tiers) {
      bool interval = tier.kind == TierKind::Interval;
      line(interval ? "\"IntervalTier\"" : "\"TextTier\"");
      line(quote(tier.name));
      line(xmin);
      line(xmax);
      if (interval) {
        auto ivs = filledIntervals(tier, tl.extent);
        line(std::to_string(ivs.size()));
        for (const auto& iv : ivs) {
          line(num(iv.range.begin.count()));
          line(num(iv.range.end.count()));
          line(quote(iv.text));
        }
      } else {
        line(std::to_string(tier.points.size()));
        for (const auto& p : tier.points) {
          line(num(p.time.count()));
          line(quote(p.text));
        }
      }
    }
    return o;
  }
  line("xmin = " + xmin + " ");
  line("xmax = " + xmax + " ");
  line(tl.tiers.empty() ? "tiers? <absent> " : "tiers? <exists> ");
  if (tl.tiers.empty()) return o;
  line("size = " + std::to_string(tl.tiers.size()) + " ");
  line("item []: ");
  for (size_t k = 0; k < tl.tiers.size(); ++k) {
    const Tier& tier = tl.tiers[k];
    bool interval = tier.kind == TierKind::Interval;
    line("    item [" + std::to_string(k + 1) + "]:");
    line(std::string("        class = ") + (interval ? "\"IntervalTier\"" : "\"TextTier\"") + " ");
    line("        name = " + quote(tier.name) + " ");
    line("        xmin = " + xmin + " ");
    line("        xmax = " + xmax + " ");
    if (interval) {
      auto ivs = filledIntervals(tier, tl.extent);
      line("        intervals: size = " + std::to_string(ivs.size()) + " ");
      for (size_t i = 0; i < ivs.size(); ++i) {
        line("        intervals [" + std::to_string(i + 1) + "]:");
        line("            xmin = " + num(ivs[i].range.begin.count()) + " ");
        line("            xmax = " + num(ivs[i].range.end.count()) + " ");
        line("            text = " + quote(ivs[i].text) + " ");
      }
    } else {
      line("        points: size = " + std::to_string(tier.points.size()) + " ");
      for (size_t i = 0; i < tier.points.size(); ++i) {
        line("        points [" + std::to_string(i + 1) + "]:");
        line("            number = " + num(tier.points[i].time.count()) + " ");
        line("            mark = " + quote(tier.points[i].text) + " ");
      }
    }
  }
  return o;
}

}  // namespace thead::core::detail
