#pragma once
// A pronunciation lexicon: words to phoneme strings in the thesis alphabet, read from CMUdict
// (the cmudict-en-us.dict of pocketsphinx-en-us), and text to phonemes with the words it
// doesn't know reported. (Letter-to-sound for unknown words comes with the TTS front end.)

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "thead/phonetics/Phoneme.h"

namespace thead::core {

/// One way to say a word: phonemes of the thesis alphabet (diphthongs already split).
using Pronunciation = std::vector<Phoneme>;

/// Calls f(word, phones, line) for each entry of CMUdict text: comments ("#", ";;;") skipped,
/// alternates "word(2)" given as "word", phones as written (upper case, stress digits kept).
/// Throws DataError naming source and line for an entry without phones.
void forEachCmudictEntry(
    std::string_view text, const std::filesystem::path& source,
    const std::function<void(std::string_view word, const std::vector<std::string_view>& phones, int line)>& f);

class Lexicon {
 public:
  /// Where Debian's pocketsphinx-en-us puts CMUdict.
  static std::filesystem::path defaultCmudictPath();

  /// Reads a CMUdict file ("word PH PH ...", alternates as "word(2)", "#" comments).
  /// Throws IoError if unreadable, DataError naming file and line for an unknown phone.
  static Lexicon loadCmudict(const std::filesystem::path& path);
  static Lexicon parseCmudict(std::string_view text, const std::filesystem::path& source);

  /// Adds a pronunciation (word normalized as by normalizeWord); duplicates are ignored.
  void add(std::string_view word, Pronunciation pronunciation);
  /// All pronunciations of a word, the main one first; nullptr if the word is unknown.
  /// The word is normalized first (lower case, curly apostrophes straightened).
  const std::vector<Pronunciation>* find(std::string_view word) const;
  size_t wordCount() const { return entries_.size(); }

 private:
  std::unordered_map<std::string, std::vector<Pronunciation>> entries_;
};

/// Lower-cases ASCII, turns ’ into ', strips leading/trailing apostrophes and hyphens except
/// in words that CMUdict spells with them ('bout).
std::string normalizeWord(std::string_view word);

/// Splits text into words: letters (any script), digits, and apostrophes or hyphens inside a
/// word; everything else separates. Words come back as written (not normalized).
std::vector<std::string> tokenizeWords(std::string_view utf8);

/// A text as words and the phonemes of each (the lexicon's main pronunciation).
struct Transcription {
  std::vector<std::string> words;
  std::vector<Pronunciation> pronunciations;  ///< one per word; empty for an unknown word
  std::vector<std::string> unknownWords;      ///< distinct, in order of first appearance
  /// The phonemes of all known words in order, without silences.
  Pronunciation phonemes() const;
};

/// Transcribes a text: each word looked up as it is, then without a possessive 's, then (for
/// hyphenated words) part by part.
Transcription transcribe(const Lexicon& lexicon, std::string_view utf8);

}  // namespace thead::core
