#include "thead/phonetics/Syllabifier.h"

#include <algorithm>
#include <array>

namespace thead::core {
namespace {

using P = Phoneme;

bool inList(Phoneme p, std::initializer_list<Phoneme> list) {
  return std::find(list.begin(), list.end(), p) != list.end();
}

}  // namespace

bool isLegalOnset(std::span<const Phoneme> c) {
  if (c.empty()) return true;
  for (Phoneme p : c)
    if (isVowel(p) || p == P::Sil) return false;
  if (c.size() == 1) return c[0] != P::Ng && c[0] != P::Q;
  bool liquidGlide2 = inList(c[1], {P::R, P::L, P::W, P::Y});
  if (c.size() == 2) {
    Phoneme a = c[0], b = c[1];
    if (a == P::S) return inList(b, {P::P, P::T, P::K, P::M, P::N, P::L, P::W, P::F});
    if (!liquidGlide2) return false;
    if (b == P::R) return inList(a, {P::P, P::B, P::T, P::D, P::K, P::G, P::F, P::Th, P::Sh});
    if (b == P::L) return inList(a, {P::P, P::B, P::K, P::G, P::F});
    if (b == P::W) return inList(a, {P::T, P::D, P::K, P::G, P::Th, P::Hh});
    return inList(a, {P::P, P::B, P::K, P::G, P::M, P::F, P::V, P::Hh, P::N});  // + y ("cute", "few")
  }
  if (c.size() == 3 && c[0] == P::S) {
    Phoneme a = c[1], b = c[2];
    if (b == P::R) return inList(a, {P::P, P::T, P::K});
    if (b == P::L) return inList(a, {P::P, P::K});
    if (b == P::W) return a == P::K;
    if (b == P::Y) return inList(a, {P::P, P::K, P::T, P::M});
  }
  return false;
}

std::vector<size_t> syllableStarts(std::span<const Phoneme> word) {
  std::vector<size_t> starts;
  if (word.empty()) return starts;
  std::vector<size_t> nuclei;
  for (size_t i = 0; i < word.size(); ++i)
    if (isVowel(word[i])) nuclei.push_back(i);
  starts.push_back(0);
  for (size_t k = 1; k < nuclei.size(); ++k) {
    size_t prev = nuclei[k - 1], next = nuclei[k];
    size_t start = next;  // longest legal onset ending right before the next nucleus
    while (start > prev + 1 && isLegalOnset(word.subspan(start - 1, next - start + 1))) --start;
    starts.push_back(start);
  }
  return starts;
}

Tier syllabifyTier(const Tier& phones, const Tier& words, PhoneSet set) {
  Tier out = Tier::intervalTier(std::string(tier_names::kSyllables));
  for (const auto& word : words.intervals) {
    std::vector<const LabelInterval*> inWord;
    for (const auto& ph : phones.intervals) {
      Seconds mid = ph.range.center();
      if (word.range.contains(mid)) inWord.push_back(&ph);
    }
    if (inWord.empty()) continue;
    std::vector<Phoneme> units;
    std::vector<size_t> unitOwner;
    for (size_t i = 0; i < inWord.size(); ++i) {
      PhoneMapping m = mapPhone(set, inWord[i]->text);
      // One unit per phone decides its role: a diphthong counts as its (vowel) first unit.
      units.push_back(m.known() ? m.units.front() : Phoneme::T);
      unitOwner.push_back(i);
    }
    std::vector<size_t> starts = syllableStarts(units);
    for (size_t s = 0; s < starts.size(); ++s) {
      size_t b = starts[s], e = s + 1 < starts.size() ? starts[s + 1] : units.size();
      std::string label;
      for (size_t i = b; i < e; ++i) label += (label.empty() ? "" : " ") + inWord[i]->text;
      out.intervals.push_back({{inWord[b]->range.begin, inWord[e - 1]->range.end}, label});
    }
  }
  return out;
}

}  // namespace thead::core
