#pragma once
// Internal: one parser/formatter pair per format. Parsers throw DataError with file and line.

#include <filesystem>
#include <string>
#include <string_view>

#include "thead/labels/LabelTimeline.h"

namespace thead::core::detail {

LabelTimeline parseTextGrid(std::string_view utf8, const std::filesystem::path& path);
std::string formatTextGrid(const LabelTimeline& tl, bool shortFormat);
bool looksLikeShortTextGrid(std::string_view utf8);

LabelTimeline parseThesis(std::string_view utf8, const std::filesystem::path& path);
std::string formatThesis(const LabelTimeline& tl, const std::string& fileLabel);

LabelTimeline parseAudacity(std::string_view utf8, const std::filesystem::path& path, const std::string& tierName);
std::string formatAudacity(const Tier& tier);

/// "start end label" files with integer times in units of unitsPerSecond (GRID, TIMIT).
/// With splitOverlaps, a label that starts before the previous one ends (TIMIT words that share
/// a phone) moves the boundary between them to the middle of the overlap; otherwise that is an error.
LabelTimeline parseUnitFile(std::string_view utf8, const std::filesystem::path& path, double unitsPerSecond,
                            const std::string& tierName, bool splitOverlaps = false);
/// With a non-empty gapLabel, gaps (and the stretches before/after the tier within extent)
/// are written as intervals with that label, as GRID files do with "sil".
std::string formatUnitFile(const Tier& tier, double unitsPerSecond, const TimeRange& extent, std::string_view gapLabel);

}  // namespace thead::core::detail
