#pragma once
// Reading and writing label files in every supported format through one entry point.
//
// Formats (names as used by `thead convert --from/--to`):
//   thesis          the phoneme file of the thesis, Fig. 2.15 ("end : phone : syllable : word")
//   textgrid        Praat TextGrid, long text format
//   textgrid-short  Praat TextGrid, short text format
//   audacity        Audacity label track (start<TAB>end<TAB>label, seconds)
//   align           GRID corpus word alignment (start end word, units of 1/25000 s)
//   timit-phn       TIMIT phone file (start end label, sample units, 16 kHz by default)
//   timit-wrd       TIMIT word file (same layout, words). TIMIT words that share a phone
//                   overlap; reading moves their boundary to the middle of the overlap, since
//                   our tiers do not overlap.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Text.h"
#include "thead/labels/LabelTimeline.h"

namespace thead::core {

enum class LabelFormat { Thesis, TextGridLong, TextGridShort, Audacity, GridAlign, TimitPhn, TimitWrd };

/// The format's name as listed above.
std::string_view formatName(LabelFormat format);
/// Parses a format name (as listed above; "praat" = textgrid, "grid" = align); nullopt if unknown.
std::optional<LabelFormat> formatFromName(std::string_view name);
/// All format names, for help texts.
std::vector<std::string_view> allFormatNames();

/// The format to write for a file name: .TextGrid -> textgrid, .align -> align, .wrd -> timit-wrd,
/// .phn -> thesis (the project's own phoneme files; use --to timit-phn for TIMIT),
/// .txt/.labels -> audacity. nullopt for other extensions.
std::optional<LabelFormat> formatForExtension(const std::filesystem::path& path);

/// Guesses the format of file content: TextGrid by its header (long or short by layout),
/// thesis by its " : " fields, TIMIT/GRID by integer fields (the extension decides which),
/// Audacity by decimal times. nullopt if none fits.
std::optional<LabelFormat> detectFormat(const std::filesystem::path& path, std::string_view utf8);

struct LabelReadOptions {
  std::optional<LabelFormat> format;  ///< nullopt: detect from content and extension
  double timitSampleRate = 16000.0;   ///< Hz; TIMIT times are sample numbers at this rate
  /// Tier name given to single-tier formats (Audacity); empty: "phones" for TIMIT .phn,
  /// "words" for .wrd and .align, the file's stem for Audacity.
  std::string tierName;

  bool isValid(std::string* why = nullptr) const;
};

struct LabelWriteOptions {
  std::optional<LabelFormat> format;           ///< nullopt: from the output file's extension
  TextEncoding encoding = TextEncoding::Utf8;  ///< TextGrid may be UTF-16; others are UTF-8
  /// For single-tier formats (Audacity, align, TIMIT): the tier to write; empty picks "words"
  /// for align/timit-wrd, "phones" for timit-phn and Audacity (else the first tier).
  std::string tier;
  double timitSampleRate = 16000.0;  ///< Hz
  /// Name in the thesis file's "separator : file NAME" line; empty: the output file's stem
  /// (writeLabels) or "labels" (formatLabels).
  std::string sentenceName;

  bool isValid(std::string* why = nullptr) const;
};

/// Reads a label file. Throws IoError if it can't be read; DataError naming file and line for
/// malformed content or an undetectable format.
LabelTimeline readLabels(const std::filesystem::path& path, const LabelReadOptions& options = {});

/// Parses label file content already in memory (UTF-8). `path` is used for messages and for
/// format detection by extension.
LabelTimeline parseLabels(std::string_view utf8, const std::filesystem::path& path,
                          const LabelReadOptions& options = {});

/// Formats a timeline in a format (UTF-8 text). Throws DataError if the timeline can't be
/// expressed in it (no tier to write, overlapping intervals).
std::string formatLabels(const LabelTimeline& timeline, LabelFormat format, const LabelWriteOptions& options = {});

/// Writes a timeline to a file (atomically: a crash leaves the old file or the new one).
void writeLabels(const LabelTimeline& timeline, const std::filesystem::path& path,
                 const LabelWriteOptions& options = {});

}  // namespace thead::core
