#include "thead/labels/LabelEdit.h"

#include <algorithm>
#include <cmath>

namespace thead::core {

namespace {
bool same(Seconds a, Seconds b) { return std::abs((a - b).count()) <= kBoundaryTolerance.count(); }
}  // namespace

std::vector<Seconds> boundaries(const Tier& tier) {
  std::vector<Seconds> out;
  for (const auto& iv : tier.intervals)
    for (Seconds t : {iv.range.begin, iv.range.end})
      if (out.empty() || !same(out.back(), t)) out.push_back(t);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(), same), out.end());
  return out;
}

std::optional<std::string> moveBoundary(LabelTimeline& timeline, std::string_view tierName, Seconds at, Seconds to,
                                        Seconds minDuration) {
  const Tier* named = timeline.findTier(tierName);
  if (!named || named->kind != TierKind::Interval) return "there is no interval tier \"" + std::string(tierName) + "\"";
  bool found = false;
  for (const auto& iv : named->intervals) found = found || same(iv.range.begin, at) || same(iv.range.end, at);
  if (!found) return "tier \"" + std::string(tierName) + "\" has no boundary there";
  if (to < timeline.extent.begin || to > timeline.extent.end) return "a boundary must stay inside the recording";
  // Check every tier first, then move: all or nothing.
  LabelTimeline edited = timeline;
  for (auto& tier : edited.tiers) {
    if (tier.kind != TierKind::Interval) continue;
    for (size_t i = 0; i < tier.intervals.size(); ++i) {
      LabelInterval& iv = tier.intervals[i];
      const bool b = same(iv.range.begin, at), e = same(iv.range.end, at);
      if (b) iv.range.begin = to;
      if (e) iv.range.end = to;
      if ((b || e) && iv.range.duration() < minDuration)
        return "the move would leave \"" + iv.text + "\" (tier " + tier.name + ") shorter than " +
               std::to_string(static_cast<int>(std::lround(minDuration.count() * 1000))) + " ms";
      if (b && i > 0 && tier.intervals[i - 1].range.end > to + kBoundaryTolerance &&
          !same(tier.intervals[i - 1].range.end, at))
        return "the move would cross \"" + tier.intervals[i - 1].text + "\" (tier " + tier.name + ")";
      if (e && i + 1 < tier.intervals.size() && tier.intervals[i + 1].range.begin < to - kBoundaryTolerance &&
          !same(tier.intervals[i + 1].range.begin, at))
        return "the move would cross \"" + tier.intervals[i + 1].text + "\" (tier " + tier.name + ")";
    }
  }
  if (auto p = edited.problem()) return *p;
  timeline = std::move(edited);
  return std::nullopt;
}

std::optional<std::string> relabel(LabelTimeline& timeline, std::string_view tierName, size_t index, std::string text) {
  Tier* tier = timeline.findTier(tierName);
  if (!tier || tier->kind != TierKind::Interval) return "there is no interval tier \"" + std::string(tierName) + "\"";
  if (index >= tier->intervals.size())
    return "tier \"" + std::string(tierName) + "\" has no interval " + std::to_string(index);
  if (text.empty()) return "a label cannot be empty (leave a gap instead)";
  tier->intervals[index].text = std::move(text);
  return std::nullopt;
}

}  // namespace thead::core
