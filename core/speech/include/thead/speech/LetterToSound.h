#pragma once
// Pronunciations by rule for words no lexicon has: Flite's CMU lexicon with its letter-to-sound
// rules (the same the TTS uses). Thread-safe.

#include <string>
#include <vector>

#include "thead/phonetics/Lexicon.h"

namespace thead::core {

/// CMU phones (upper case, no stress) of a word as Flite would say it; empty if it has none.
std::vector<std::string> lettersToSoundCmu(const std::string& word);

/// The same in the thesis alphabet (diphthongs split).
Pronunciation lettersToSound(const std::string& word);

}  // namespace thead::core
