#include "thead/labels/LabelTimeline.h"

#include <algorithm>
#include <array>

#include "thead/base/Text.h"

namespace thead::core {

bool isSilenceLabel(std::string_view label) {
  std::string l = toLowerAscii(trim(label));
  return l == "sil" || l == "pau" || l == "h#" || l == "sp" || l == "<sil>" || l.empty();
}

std::optional<TimeRange> Tier::span() const {
  if (kind == TierKind::Interval) {
    if (intervals.empty()) return std::nullopt;
    return TimeRange{intervals.front().range.begin, intervals.back().range.end};
  }
  if (points.empty()) return std::nullopt;
  return TimeRange{points.front().time, points.back().time};
}

std::optional<std::string> Tier::problem() const {
  if (kind == TierKind::Interval) {
    for (size_t i = 0; i < intervals.size(); ++i) {
      const auto& iv = intervals[i];
      std::string where = "interval " + std::to_string(i + 1) + " (\"" + iv.text + "\")";
      if (!iv.range.valid()) return where + " ends before it starts";
      if (iv.range.begin.count() < 0) return where + " starts before time 0";
      if (iv.text.empty()) return where + " has no label";
      if (i > 0 && iv.range.begin < intervals[i - 1].range.end - Seconds(1e-9))
        return where + " overlaps the one before it";
    }
  } else {
    for (size_t i = 0; i < points.size(); ++i) {
      std::string where = "point " + std::to_string(i + 1) + " (\"" + points[i].text + "\")";
      if (points[i].time.count() < 0) return where + " is before time 0";
      if (i > 0 && points[i].time < points[i - 1].time) return where + " is earlier than the one before it";
    }
  }
  return std::nullopt;
}

const LabelInterval* Tier::intervalAt(Seconds t) const {
  auto it = std::upper_bound(intervals.begin(), intervals.end(), t,
                             [](Seconds v, const LabelInterval& iv) { return v < iv.range.begin; });
  if (it == intervals.begin()) return nullptr;
  --it;
  return it->range.contains(t) ? &*it : nullptr;
}

const Tier* LabelTimeline::findTier(std::string_view name) const {
  std::string wanted = toLowerAscii(name);
  for (const auto& t : tiers)
    if (toLowerAscii(t.name) == wanted) return &t;
  return nullptr;
}

Tier* LabelTimeline::findTier(std::string_view name) {
  return const_cast<Tier*>(static_cast<const LabelTimeline*>(this)->findTier(name));
}

namespace {
template <size_t N>
const Tier* findAny(const LabelTimeline& tl, const std::array<std::string_view, N>& names) {
  for (auto n : names)
    if (const Tier* t = tl.findTier(n); t && t->kind == TierKind::Interval) return t;
  return nullptr;
}
}  // namespace

const Tier* LabelTimeline::phones() const {
  return findAny(
      *this, std::array<std::string_view, 6>{tier_names::kPhones, "phone", "phonemes", "phoneme", "segments", "phn"});
}
const Tier* LabelTimeline::words() const {
  return findAny(*this, std::array<std::string_view, 3>{tier_names::kWords, "word", "wrd"});
}
const Tier* LabelTimeline::syllables() const {
  return findAny(*this, std::array<std::string_view, 3>{tier_names::kSyllables, "syllable", "syl"});
}

void LabelTimeline::coverAllTiers() {
  bool first = extent.duration().count() == 0 && extent.begin.count() == 0;
  for (const auto& t : tiers) {
    auto s = t.span();
    if (!s) continue;
    if (first) {
      extent = *s;
      extent.begin = std::min(extent.begin, Seconds(0.0));
      first = false;
    } else {
      extent.begin = std::min(extent.begin, s->begin);
      extent.end = std::max(extent.end, s->end);
    }
  }
}

std::optional<std::string> LabelTimeline::problem() const {
  if (!extent.valid()) return "the timeline ends before it starts";
  for (const auto& t : tiers)
    if (auto p = t.problem()) return "tier \"" + t.name + "\": " + *p;
  return std::nullopt;
}

}  // namespace thead::core
