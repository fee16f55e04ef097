#pragma once
// Corpus design (thesis §2.4.5, Fig. 2.9, 2.10): which tri-visemes (three consecutive
// phonemes seen as visemes) a text corpus covers at each level of the viseme hierarchy.
//
// A word list counts each word on its own (every pronunciation the lexicon has); a sentence
// file counts each line as one utterance, tri-visemes running across word boundaries. An
// unknown word breaks the phoneme sequence there. Silence takes no part: tri-visemes are
// triples of speech visemes, so a level with n classes has n^3 possible tri-visemes.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/phonetics/Lexicon.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core {

enum class CorpusKind { WordList, Sentences };

/// A corpus to measure: a file of words (one a line) or of sentences (one a line).
struct CorpusSpec {
  std::string name;  ///< shown in tables and plots
  CorpusKind kind = CorpusKind::WordList;
  std::filesystem::path path;

  /// From a command-line argument "NAME=PATH" or "PATH" (the name is then the file's stem).
  static CorpusSpec fromArgument(const std::string& argument, CorpusKind kind);
};

struct CoverageOptions {
  std::vector<int> levels;        ///< levels to measure; empty = every level of the hierarchy
  bool allPronunciations = true;  ///< word lists: count every pronunciation, not just the first
  size_t unknownSampleSize = 10;  ///< unknown words kept per corpus, for the report
  /// Pronounces words the lexicon doesn't have (e.g. letter-to-sound rules); returns an empty
  /// pronunciation when it can't. Called from one thread. Unset: such words are skipped.
  std::function<Pronunciation(const std::string& word)> fallback;

  bool isValid(const VisemeHierarchy& visemes, std::string* why = nullptr) const;
};

/// What one corpus covers.
struct CorpusCoverage {
  CorpusSpec corpus;
  std::string error;   ///< non-empty if the corpus could not be read (others go on)
  uint64_t lines = 0;  ///< words (word list) or sentences read
  uint64_t wordTokens = 0;
  uint64_t unknownTokens = 0;              ///< word tokens neither the lexicon nor the fallback pronounce (skipped)
  uint64_t fallbackTokens = 0;             ///< word tokens pronounced by the fallback
  std::vector<std::string> unknownSample;  ///< a few of them
  std::vector<uint64_t> triVisemeTokens;   ///< per measured level: tri-visemes with repeats (corpus size)
  std::vector<uint64_t> distinct;          ///< per measured level: distinct tri-visemes
};

struct CoverageReport {
  std::vector<int> levels;       ///< measured levels
  std::vector<int> classCounts;  ///< viseme classes at each measured level
  std::vector<CorpusCoverage> corpora;
  bool cancelled = false;

  /// distinct / n^3 for corpus c at measured level index k.
  double fractionOfPossible(size_t c, size_t k) const;
  /// distinct / (largest distinct of any corpus) at measured level index k (Fig. 2.10).
  double relativeToLargest(size_t c, size_t k) const;
  /// The table of Fig. 2.9: one row per corpus, coverage in percent per level, plus sizes.
  std::string table() const;
};

/// Measures the corpora. A corpus that cannot be read gets an error in its entry; the others
/// are measured. Reports progress by bytes read; stops early (cancelled = true) on request.
CoverageReport computeCoverage(const std::vector<CorpusSpec>& corpora, const Lexicon& lexicon,
                               const VisemeHierarchy& visemes, const CoverageOptions& options, ProgressSink& progress);

/// Draws Fig. 2.10 for one measured level (index k): x = corpus size in tri-visemes (log),
/// y = coverage relative to the largest corpus; and writes it as PNG. Throws IoError.
void writeCoveragePlot(const CoverageReport& report, size_t levelIndex, const std::filesystem::path& png);

/// Draws the graph of Fig. 2.9: coverage (fraction of n^3) against the number of visemes n,
/// one line per corpus, over the measured levels; writes it as PNG. Throws IoError.
void writeCoverageByLevelPlot(const CoverageReport& report, const std::filesystem::path& png);

}  // namespace thead::core
