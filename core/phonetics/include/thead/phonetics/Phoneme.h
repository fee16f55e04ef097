#pragma once
// The phoneme inventory of the thesis (§2.4.2, Fig. 2.6): the DARPAbet with its diphthongs
// split into two basic units ("boy" = b ao y), 36 units of speech, plus silence.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace thead::core {

/// One of the 36 phonemes of the thesis alphabet, or silence.
enum class Phoneme : uint8_t {
  Sil,
  // vowels (11)
  Aa,
  Ae,
  Ah,
  Ao,
  Ax,
  Eh,
  Ih,
  Iy,
  Ow,
  Uh,
  Uw,
  // consonants (25)
  B,
  Ch,
  D,
  Dh,
  F,
  G,
  Hh,
  Jh,
  K,
  L,
  M,
  N,
  Ng,
  P,
  Q,
  R,
  S,
  Sh,
  T,
  Th,
  V,
  W,
  Y,
  Z,
  Zh,
};

inline constexpr int kPhonemeCount = 37;        ///< including silence
inline constexpr int kSpeechPhonemeCount = 36;  ///< the thesis's count, silence excluded

enum class PhonemeKind { Silence, Vowel, Consonant };

/// Articulatory description of a phoneme, after Fig. 2.6.
struct PhonemeInfo {
  Phoneme phoneme;
  std::string_view name;  ///< DARPAbet name in lower case ("aa", "sh"); "sil" for silence
  PhonemeKind kind;
  std::string_view example;       ///< an English word with the sound ("pot")
  std::string_view articulation;  ///< "stop-bilabial-voiced", "vowel-back-rounded", ...
};

/// All 37 entries, silence first, in enum order.
std::span<const PhonemeInfo> phonemeTable();
const PhonemeInfo& phonemeInfo(Phoneme p);
std::string_view phonemeName(Phoneme p);
/// The phoneme of a thesis-alphabet name, ASCII case-insensitive ("SIL" and "sil" = silence).
/// Diphthong names are not phonemes here; see splitDiphthong.
std::optional<Phoneme> phonemeFromName(std::string_view name);
inline bool isVowel(Phoneme p) { return phonemeInfo(p).kind == PhonemeKind::Vowel; }
/// m, b, p: the lips close (the closures of synthesis and of the closure corrector).
inline bool isBilabial(Phoneme p) { return p == Phoneme::M || p == Phoneme::B || p == Phoneme::P; }
inline int index(Phoneme p) { return static_cast<int>(p); }

/// The DARPAbet diphthongs of Fig. 2.6 and the two units each is approximated by (§2.4.2):
/// aw = aa w, ay = aa y, ey = eh y, oy = ao y, el = ax l, en = ax n, em = ax m, er = ax r.
/// nullopt for names that are not diphthongs.
std::optional<std::array<Phoneme, 2>> splitDiphthong(std::string_view name);

}  // namespace thead::core
