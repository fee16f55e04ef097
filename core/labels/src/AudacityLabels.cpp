// Audacity label tracks: one label a line, "start<TAB>end<TAB>text", times in seconds; a line
// starting with "\" after a label holds its spectral selection (frequencies), which we skip.
// A track whose labels all have start == end reads as a point tier.

#include <algorithm>
#include <cstdio>

#include "Formats.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core::detail {

LabelTimeline parseAudacity(std::string_view utf8, const std::filesystem::path& path, const std::string& tierName) {
  std::vector<LabelInterval> items;
  int lineNo = 0;
  for (std::string_view raw : splitLines(utf8)) {
    ++lineNo;
    std::string_view line = trim(raw);
    if (line.empty() || line.front() == '\\') continue;
    std::vector<std::string_view> f = splitOn(raw, '\t');
    if (f.size() < 2) {  // tolerate space-separated files written by hand
      auto ws = splitWhitespace(raw);
      f.assign(ws.begin(), ws.begin() + std::min<size_t>(ws.size(), 2));
      if (ws.size() > 2) {
        const char* restBegin = ws[2].data();
        f.emplace_back(restBegin, static_cast<size_t>(raw.data() + raw.size() - restBegin));
      }
    }
    if (f.size() < 2)
      throw DataError("Audacity labels: expected \"start<TAB>end<TAB>label\"", ErrorContext::atLine(path, lineNo));
    auto b = parseDouble(f[0]);
    auto e = parseDouble(f[1]);
    if (!b || !e)
      throw DataError(
          "Audacity labels: start and end must be numbers of seconds, got \"" + std::string(trim(raw)) + "\"",
          ErrorContext::atLine(path, lineNo));
    if (*e < *b) throw DataError("Audacity labels: label ends before it starts", ErrorContext::atLine(path, lineNo));
    std::string text = f.size() > 2 ? std::string(trim(f[2])) : std::string();
    for (size_t k = 3; k < f.size(); ++k) text += "\t" + std::string(f[k]);
    if (text.empty()) continue;
    items.push_back({{Seconds(*b), Seconds(*e)}, std::move(text)});
  }
  std::stable_sort(items.begin(), items.end(),
                   [](const LabelInterval& a, const LabelInterval& b) { return a.range.begin < b.range.begin; });
  bool allPoints = !items.empty();
  for (const auto& it : items) allPoints = allPoints && it.range.begin == it.range.end;
  LabelTimeline tl;
  Tier tier = allPoints ? Tier::pointTier(tierName) : Tier::intervalTier(tierName);
  for (auto& it : items) {
    if (allPoints)
      tier.points.push_back({it.range.begin, std::move(it.text)});
    else
      tier.intervals.push_back(std::move(it));
  }
  if (auto p = tier.problem())
    throw DataError("Audacity labels: " + *p + " (our label tiers cannot overlap)", ErrorContext::inFile(path));
  tl.tiers.push_back(std::move(tier));
  tl.coverAllTiers();
  return tl;
}

std::string formatAudacity(const Tier& tier) {
  std::string o;
  auto t = [](Seconds s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", s.count());
    return std::string(buf);
  };
  if (tier.kind == TierKind::Interval) {
    for (const auto& iv : tier.intervals) o += t(iv.range.begin) + "\t" + t(iv.range.end) + "\t" + iv.text + "\n";
  } else {
    for (const auto& p : tier.points) o += t(p.time) + "\t" + t(p.time) + "\t" + p.text + "\n";
  }
  return o;
}

}  // namespace thead::core::detail
