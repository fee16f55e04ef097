#pragma once
// The one in-memory model of every label file: a timeline with named tiers of intervals
// (phones, syllables, words) or points (prosodic events). Readers and writers of each file
// format convert to and from it.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Time.h"

namespace thead::core {

/// Canonical tier names; readers name tiers with these where the format implies them.
namespace tier_names {
inline constexpr std::string_view kPhones = "phones";
inline constexpr std::string_view kSyllables = "syllables";
inline constexpr std::string_view kWords = "words";
}  // namespace tier_names

enum class TierKind { Interval, Point };

/// True for the labels corpora and tools use for silence or pauses: sil, SIL, pau, h#, sp,
/// <sil>, and the empty label (ASCII case-insensitive).
bool isSilenceLabel(std::string_view label);

/// A labelled stretch of time [range.begin, range.end).
struct LabelInterval {
  TimeRange range;
  std::string text;  ///< UTF-8; never empty in a tier (gaps are unlabelled time)
  friend bool operator==(const LabelInterval&, const LabelInterval&) = default;
};

/// A labelled instant (a pitch accent, a phrase boundary, an expression marker).
struct LabelPoint {
  Seconds time{0.0};
  std::string text;
  friend bool operator==(const LabelPoint&, const LabelPoint&) = default;
};

/// One tier: intervals sorted by time, not overlapping, gaps allowed (gaps are unlabelled);
/// or points sorted by time. Only the vector matching kind is used.
struct Tier {
  std::string name;
  TierKind kind = TierKind::Interval;
  std::vector<LabelInterval> intervals;
  std::vector<LabelPoint> points;

  static Tier intervalTier(std::string name) { return {std::move(name), TierKind::Interval, {}, {}}; }
  static Tier pointTier(std::string name) { return {std::move(name), TierKind::Point, {}, {}}; }

  size_t size() const { return kind == TierKind::Interval ? intervals.size() : points.size(); }
  bool empty() const { return size() == 0; }
  /// The span from the first item's start to the last item's end; nullopt when empty.
  std::optional<TimeRange> span() const;
  /// Describes the first broken invariant (unsorted, overlapping, negative, empty text).
  std::optional<std::string> problem() const;
  /// The interval containing t (nullptr in a gap or for a point tier).
  const LabelInterval* intervalAt(Seconds t) const;
  friend bool operator==(const Tier&, const Tier&) = default;
};

/// A labelled timeline: the extent of the recording and its tiers.
struct LabelTimeline {
  TimeRange extent;  ///< start and end of the labelled recording (Praat's xmin/xmax)
  std::vector<Tier> tiers;

  /// The tier with this name (ASCII case-insensitive), or nullptr.
  const Tier* findTier(std::string_view name) const;
  Tier* findTier(std::string_view name);
  /// The phone/word/syllable tier, also found under common aliases ("phone", "phonemes",
  /// "segments", "word", "syllable", ...).
  const Tier* phones() const;
  const Tier* words() const;
  const Tier* syllables() const;
  /// Grows extent to cover every item of every tier.
  void coverAllTiers();
  /// Describes the first broken invariant of any tier, naming the tier; nullopt when valid.
  std::optional<std::string> problem() const;
  friend bool operator==(const LabelTimeline&, const LabelTimeline&) = default;
};

}  // namespace thead::core
