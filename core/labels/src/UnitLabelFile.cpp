// "start end label" files with whole-number times: GRID .align (1/25000 s) and TIMIT
// .phn/.wrd (samples at 16 kHz).

#include "Formats.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core::detail {

LabelTimeline parseUnitFile(std::string_view utf8, const std::filesystem::path& path, double unitsPerSecond,
                            const std::string& tierName, bool splitOverlaps) {
  Tier tier = Tier::intervalTier(tierName);
  int lineNo = 0;
  int64_t lastEnd = 0;
  for (std::string_view raw : splitLines(utf8)) {
    ++lineNo;
    auto f = splitWhitespace(raw);
    if (f.empty()) continue;
    auto fail = [&](const std::string& what) {
      throw DataError(what + " in \"" + std::string(trim(raw)) + "\"", ErrorContext::atLine(path, lineNo));
    };
    if (f.size() < 3) fail("expected \"start end label\"");
    auto b = parseInt(f[0]);
    auto e = parseInt(f[1]);
    if (!b || !e) fail("start and end must be whole numbers (units of 1/" + formatShortest(unitsPerSecond) + " s)");
    if (*b < 0) fail("start is negative");
    if (*e < *b) fail("label ends before it starts");
    Seconds begin = fromUnits(*b, unitsPerSecond);
    if (*b < lastEnd) {
      auto& prev = tier.intervals.back().range;
      if (!splitOverlaps || *e <= lastEnd || prev.begin >= begin) fail("label overlaps the one before it");
      Seconds mid = (begin + prev.end) / 2.0;
      prev.end = mid;
      begin = mid;
    }
    lastEnd = *e;
    std::string text(f[2]);
    for (size_t k = 3; k < f.size(); ++k) text += " " + std::string(f[k]);
    tier.intervals.push_back({{begin, fromUnits(*e, unitsPerSecond)}, std::move(text)});
  }
  if (tier.intervals.empty()) throw DataError("label file has no labels", ErrorContext::inFile(path));
  LabelTimeline tl;
  tl.tiers.push_back(std::move(tier));
  tl.coverAllTiers();
  return tl;
}

std::string formatUnitFile(const Tier& tier, double unitsPerSecond, const TimeRange& extent,
                           std::string_view gapLabel) {
  if (tier.kind != TierKind::Interval)
    throw DataError("tier \"" + tier.name + "\" is a point tier; this format holds intervals");
  std::string o;
  auto put = [&](Seconds b, Seconds e, std::string_view text) {
    int64_t ub = toUnits(b, unitsPerSecond), ue = toUnits(e, unitsPerSecond);
    if (ue < ub) return;
    o += std::to_string(ub) + " " + std::to_string(ue) + " " + std::string(text) + "\n";
  };
  Seconds t = extent.begin;
  for (const auto& iv : tier.intervals) {
    if (!gapLabel.empty() && toUnits(iv.range.begin, unitsPerSecond) > toUnits(t, unitsPerSecond))
      put(t, iv.range.begin, gapLabel);
    put(iv.range.begin, iv.range.end, iv.text);
    t = iv.range.end;
  }
  if (!gapLabel.empty() && toUnits(extent.end, unitsPerSecond) > toUnits(t, unitsPerSecond))
    put(t, extent.end, gapLabel);
  return o;
}

}  // namespace thead::core::detail
