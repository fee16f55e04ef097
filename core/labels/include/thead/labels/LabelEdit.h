#pragma once
// Edits of a label timeline as a technician makes them in the examiner: a boundary dragged,
// a label retyped. Each edit either applies whole or changes nothing and says why.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/labels/LabelTimeline.h"

namespace thead::core {

/// Boundaries closer than this are one boundary (the same edge in two tiers).
inline constexpr Seconds kBoundaryTolerance{1e-6};

/// The distinct interval edges of a tier, ascending.
std::vector<Seconds> boundaries(const Tier& tier);

/// Moves the boundary at `at` of the interval tier `tier` to `to`, together with the same
/// boundary in every other interval tier (so word and syllable boundaries stay on their phone
/// boundaries, as Praat does for aligned tiers). Every interval touched keeps at least
/// minDuration, and the edge stays inside the extent. Returns why not (nothing changed), or
/// nullopt when done.
std::optional<std::string> moveBoundary(LabelTimeline& timeline, std::string_view tier, Seconds at, Seconds to,
                                        Seconds minDuration = Seconds(0.005));

/// Sets the text of interval `index` of an interval tier. Returns why not (unknown tier or
/// index, empty text), or nullopt when done.
std::optional<std::string> relabel(LabelTimeline& timeline, std::string_view tier, size_t index, std::string text);

}  // namespace thead::core
