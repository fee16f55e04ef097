#include "thead/phonetics/Phoneme.h"

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {

using K = PhonemeKind;
using P = Phoneme;
constexpr std::array<PhonemeInfo, kPhonemeCount> kTable{{
    {P::Sil, "sil", K::Silence, "", "silence"},
    {P::Aa, "aa", K::Vowel, "pot", "vowel-back-open-unrounded"},
    {P::Ae, "ae", K::Vowel, "bad", "vowel-front-open"},
    {P::Ah, "ah", K::Vowel, "bud", "vowel-central-open-mid"},
    {P::Ao, "ao", K::Vowel, "bought", "vowel-back-open-mid-rounded"},
    {P::Ax, "ax", K::Vowel, "about", "vowel-central-mid (schwa)"},
    {P::Eh, "eh", K::Vowel, "bed", "vowel-front-open-mid"},
    {P::Ih, "ih", K::Vowel, "hit", "vowel-front-near-close"},
    {P::Iy, "iy", K::Vowel, "eat", "vowel-front-close-spread"},
    {P::Ow, "ow", K::Vowel, "oat", "vowel-back-close-mid-rounded"},
    {P::Uh, "uh", K::Vowel, "put", "vowel-back-near-close-rounded"},
    {P::Uw, "uw", K::Vowel, "boot", "vowel-back-close-rounded"},
    {P::B, "b", K::Consonant, "bat", "stop-bilabial-voiced"},
    {P::Ch, "ch", K::Consonant, "cheap", "affricate-voiceless"},
    {P::D, "d", K::Consonant, "dip", "stop-alveolar-voiced"},
    {P::Dh, "dh", K::Consonant, "that", "fricative-interdental-voiced"},
    {P::F, "f", K::Consonant, "fin", "fricative-labiodental-voiceless"},
    {P::G, "g", K::Consonant, "gag", "stop-velar-voiced"},
    {P::Hh, "hh", K::Consonant, "hoot", "fricative-velar-voiceless"},
    {P::Jh, "jh", K::Consonant, "jot", "affricate-voiced"},
    {P::K, "k", K::Consonant, "cot", "stop-velar-voiceless"},
    {P::L, "l", K::Consonant, "lot", "resonant-alveolar-lateral"},
    {P::M, "m", K::Consonant, "me", "nasal-bilabial"},
    {P::N, "n", K::Consonant, "net", "nasal-alveolar"},
    {P::Ng, "ng", K::Consonant, "sing", "nasal-velar"},
    {P::P, "p", K::Consonant, "pot", "stop-bilabial-voiceless"},
    {P::Q, "q", K::Consonant, "bat (glottal)", "stop-glottal"},
    {P::R, "r", K::Consonant, "rat", "resonant-alveolar-retroflex"},
    {P::S, "s", K::Consonant, "son", "fricative-alveolar-voiceless"},
    {P::Sh, "sh", K::Consonant, "shop", "fricative-alveopalatal-voiceless"},
    {P::T, "t", K::Consonant, "tip", "stop-alveolar-voiceless"},
    {P::Th, "th", K::Consonant, "thorn", "fricative-interdental-voiceless"},
    {P::V, "v", K::Consonant, "vat", "fricative-labiodental-voiced"},
    {P::W, "w", K::Consonant, "we", "resonant-bilabial"},
    {P::Y, "y", K::Consonant, "yes", "resonant-alveopalatal"},
    {P::Z, "z", K::Consonant, "zoo", "fricative-alveolar-voiced"},
    {P::Zh, "zh", K::Consonant, "measure", "fricative-alveopalatal-voiced"},
}};

struct Diphthong {
  std::string_view name;
  std::array<Phoneme, 2> units;
};
constexpr std::array<Diphthong, 8> kDiphthongs{{
    {"aw", {P::Aa, P::W}},
    {"ay", {P::Aa, P::Y}},
    {"ey", {P::Eh, P::Y}},
    {"oy", {P::Ao, P::Y}},
    {"el", {P::Ax, P::L}},
    {"en", {P::Ax, P::N}},
    {"em", {P::Ax, P::M}},
    {"er", {P::Ax, P::R}},
}};

}  // namespace

std::span<const PhonemeInfo> phonemeTable() { return kTable; }

const PhonemeInfo& phonemeInfo(Phoneme p) {
  THEAD_ASSERT(index(p) < kPhonemeCount, "phoneme out of range");
  return kTable[index(p)];
}

std::string_view phonemeName(Phoneme p) { return phonemeInfo(p).name; }

std::optional<Phoneme> phonemeFromName(std::string_view name) {
  std::string n = toLowerAscii(trim(name));
  for (const auto& e : kTable)
    if (e.name == n) return e.phoneme;
  return std::nullopt;
}

std::optional<std::array<Phoneme, 2>> splitDiphthong(std::string_view name) {
  std::string n = toLowerAscii(trim(name));
  for (const auto& d : kDiphthongs)
    if (d.name == n) return d.units;
  return std::nullopt;
}

}  // namespace thead::core
