#pragma once
// Syllables of a word from its phonemes, by the maximal onset principle, and syllable tiers
// for timelines that have phones and words but no syllables.

#include <span>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/PhoneSet.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {

/// True if the consonants form a legal English syllable onset (e.g. "s t r", "p l", "y").
bool isLegalOnset(std::span<const Phoneme> consonants);

/// Index of the first phoneme of each syllable of a word (always starts with 0). Each vowel is
/// a nucleus; the consonants between two nuclei go to the later syllable as far as they form a
/// legal onset. A word without a vowel is one syllable. Empty input gives an empty result.
std::vector<size_t> syllableStarts(std::span<const Phoneme> word);

/// A syllable tier for a timeline: the phones inside each word (labels of `set`) split into
/// syllables; each syllable is labelled with its phone labels joined by spaces. Phones outside
/// every word (silences) belong to no syllable.
Tier syllabifyTier(const Tier& phones, const Tier& words, PhoneSet set);

}  // namespace thead::core
