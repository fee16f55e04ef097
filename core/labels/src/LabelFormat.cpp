#include "thead/labels/LabelFormat.h"

#include <array>

#include "Formats.h"
#include "thead/base/Error.h"

namespace thead::core {
namespace {

struct FormatEntry {
  LabelFormat format;
  std::string_view name;
};
constexpr std::array<FormatEntry, 7> kFormats{{
    {LabelFormat::Thesis, "thesis"},
    {LabelFormat::TextGridLong, "textgrid"},
    {LabelFormat::TextGridShort, "textgrid-short"},
    {LabelFormat::Audacity, "audacity"},
    {LabelFormat::GridAlign, "align"},
    {LabelFormat::TimitPhn, "timit-phn"},
    {LabelFormat::TimitWrd, "timit-wrd"},
}};

constexpr double kGridUnitsPerSecond = 25000.0;

std::string extensionOf(const std::filesystem::path& p) { return toLowerAscii(p.extension().string()); }

const Tier& pickTier(const LabelTimeline& tl, const std::string& wanted, const Tier* preferred, LabelFormat f) {
  if (!wanted.empty()) {
    if (const Tier* t = tl.findTier(wanted)) return *t;
    std::string names;
    for (const auto& t : tl.tiers) names += (names.empty() ? "" : ", ") + t.name;
    throw DataError("no tier named \"" + wanted + "\" (tiers: " + (names.empty() ? "none" : names) + ")");
  }
  if (preferred) return *preferred;
  if (!tl.tiers.empty() && f == LabelFormat::Audacity) return tl.tiers.front();
  throw DataError(std::string("nothing to write as ") + std::string(formatName(f)) +
                  ": the timeline has no suitable tier (choose one with --tier)");
}

}  // namespace

std::string_view formatName(LabelFormat format) {
  for (const auto& e : kFormats)
    if (e.format == format) return e.name;
  return "unknown";
}

std::optional<LabelFormat> formatFromName(std::string_view name) {
  std::string n = toLowerAscii(name);
  if (n == "praat" || n == "textgrid-long") return LabelFormat::TextGridLong;
  if (n == "grid") return LabelFormat::GridAlign;
  if (n == "phn") return LabelFormat::TimitPhn;
  if (n == "wrd") return LabelFormat::TimitWrd;
  for (const auto& e : kFormats)
    if (e.name == n) return e.format;
  return std::nullopt;
}

std::vector<std::string_view> allFormatNames() {
  std::vector<std::string_view> out;
  for (const auto& e : kFormats) out.push_back(e.name);
  return out;
}

std::optional<LabelFormat> formatForExtension(const std::filesystem::path& path) {
  std::string ext = extensionOf(path);
  if (ext == ".textgrid") return LabelFormat::TextGridLong;
  if (ext == ".align") return LabelFormat::GridAlign;
  if (ext == ".wrd") return LabelFormat::TimitWrd;
  if (ext == ".phn") return LabelFormat::Thesis;
  if (ext == ".txt" || ext == ".labels") return LabelFormat::Audacity;
  return std::nullopt;
}

std::optional<LabelFormat> detectFormat(const std::filesystem::path& path, std::string_view utf8) {
  std::string_view head = trim(utf8.substr(0, 4096));
  if (head.starts_with("File type") && head.find("ooTextFile") != std::string_view::npos)
    return detail::looksLikeShortTextGrid(utf8) ? LabelFormat::TextGridShort : LabelFormat::TextGridLong;
  // GRID and TIMIT word files are known by their extension.
  std::string ext = extensionOf(path);
  if (ext == ".align") return LabelFormat::GridAlign;
  if (ext == ".wrd") return LabelFormat::TimitWrd;
  // Otherwise the first non-empty line decides between the line formats.
  std::string_view first;
  for (auto l : splitLines(utf8))
    if (!trim(l).empty()) {
      first = trim(l);
      break;
    }
  if (first.empty()) return std::nullopt;
  if (first.starts_with("separator") || first.find(" : ") != std::string_view::npos ||
      (first.find(':') != std::string_view::npos && parseDouble(splitOn(first, ':')[0])))
    return LabelFormat::Thesis;
  auto f = splitWhitespace(first);
  if (f.size() >= 3 && parseInt(f[0]) && parseInt(f[1])) {
    // Whole numbers in a .phn or another file: TIMIT sample numbers.
    return LabelFormat::TimitPhn;
  }
  if (f.size() >= 2 && parseDouble(f[0]) && parseDouble(f[1])) return LabelFormat::Audacity;
  return std::nullopt;
}

bool LabelReadOptions::isValid(std::string* why) const {
  if (!(timitSampleRate > 0)) {
    if (why) *why = "timitSampleRate must be positive";
    return false;
  }
  return true;
}

bool LabelWriteOptions::isValid(std::string* why) const {
  if (!(timitSampleRate > 0)) {
    if (why) *why = "timitSampleRate must be positive";
    return false;
  }
  bool textGrid = format && (*format == LabelFormat::TextGridLong || *format == LabelFormat::TextGridShort);
  if (format && !textGrid && (encoding == TextEncoding::Utf16BE || encoding == TextEncoding::Utf16LE)) {
    if (why) *why = "only TextGrid files can be written as UTF-16";
    return false;
  }
  return true;
}

LabelTimeline parseLabels(std::string_view utf8, const std::filesystem::path& path, const LabelReadOptions& options) {
  std::string why;
  THEAD_ASSERT(options.isValid(&why), why.c_str());
  if (trim(utf8).empty()) throw DataError("label file is empty", ErrorContext::inFile(path));
  std::optional<LabelFormat> format = options.format ? options.format : detectFormat(path, utf8);
  if (!format) {
    std::string names;
    for (auto n : allFormatNames()) names += (names.empty() ? "" : ", ") + std::string(n);
    throw DataError("cannot tell the label format; name it with --from (" + names + ")", ErrorContext::inFile(path));
  }
  LabelTimeline tl;
  std::string stem = path.stem().string();
  switch (*format) {
    case LabelFormat::TextGridLong:
    case LabelFormat::TextGridShort:
      tl = detail::parseTextGrid(utf8, path);
      break;
    case LabelFormat::Thesis:
      tl = detail::parseThesis(utf8, path);
      break;
    case LabelFormat::Audacity:
      tl = detail::parseAudacity(utf8, path,
                                 options.tierName.empty() ? (stem.empty() ? "labels" : stem) : options.tierName);
      break;
    case LabelFormat::GridAlign:
      tl = detail::parseUnitFile(utf8, path, kGridUnitsPerSecond,
                                 options.tierName.empty() ? std::string(tier_names::kWords) : options.tierName);
      break;
    case LabelFormat::TimitPhn:
      tl = detail::parseUnitFile(utf8, path, options.timitSampleRate,
                                 options.tierName.empty() ? std::string(tier_names::kPhones) : options.tierName);
      break;
    case LabelFormat::TimitWrd:
      tl = detail::parseUnitFile(utf8, path, options.timitSampleRate,
                                 options.tierName.empty() ? std::string(tier_names::kWords) : options.tierName,
                                 /*splitOverlaps=*/true);
      break;
  }
  if (auto p = tl.problem()) throw DataError(*p, ErrorContext::inFile(path));
  return tl;
}

LabelTimeline readLabels(const std::filesystem::path& path, const LabelReadOptions& options) {
  DecodedText text = readTextFile(path);
  return parseLabels(text.utf8, path, options);
}

std::string formatLabels(const LabelTimeline& timeline, LabelFormat format, const LabelWriteOptions& options) {
  if (auto p = timeline.problem()) throw DataError("cannot write labels: " + *p);
  switch (format) {
    case LabelFormat::TextGridLong:
      return detail::formatTextGrid(timeline, false);
    case LabelFormat::TextGridShort:
      return detail::formatTextGrid(timeline, true);
    case LabelFormat::Thesis:
      return detail::formatThesis(timeline, options.sentenceName.empty() ? "labels" : options.sentenceName);
    case LabelFormat::Audacity:
      return detail::formatAudacity(pickTier(timeline, options.tier, timeline.phones(), format));
    case LabelFormat::GridAlign:
      return detail::formatUnitFile(pickTier(timeline, options.tier, timeline.words(), format), kGridUnitsPerSecond,
                                    timeline.extent, "sil");
    case LabelFormat::TimitPhn:
      return detail::formatUnitFile(pickTier(timeline, options.tier, timeline.phones(), format),
                                    options.timitSampleRate, timeline.extent, "");
    case LabelFormat::TimitWrd:
      return detail::formatUnitFile(pickTier(timeline, options.tier, timeline.words(), format), options.timitSampleRate,
                                    timeline.extent, "");
  }
  return {};
}

void writeLabels(const LabelTimeline& timeline, const std::filesystem::path& path, const LabelWriteOptions& options) {
  std::optional<LabelFormat> format = options.format ? options.format : formatForExtension(path);
  if (!format)
    throw DataError("cannot tell which label format to write from the extension \"" + path.extension().string() +
                        "\"; name it with --to",
                    ErrorContext::inFile(path));
  LabelWriteOptions o = options;
  o.format = format;
  std::string why;
  if (!o.isValid(&why)) throw DataError(why, ErrorContext::inFile(path));
  std::string text;
  try {
    if (o.sentenceName.empty()) o.sentenceName = path.stem().string();
    text = formatLabels(timeline, *format, o);
  } catch (const DataError& e) {
    throw DataError(e.message(), ErrorContext::inFile(path));
  }
  writeTextFile(path, text, o.encoding);
}

}  // namespace thead::core
