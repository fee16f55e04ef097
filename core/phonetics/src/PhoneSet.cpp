#include "thead/phonetics/PhoneSet.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "thead/base/Text.h"

namespace thead::core {
namespace {

using P = Phoneme;

PhoneMapping one(Phoneme p) { return {{p}, false}; }

PhoneMapping thesisOrDiphthong(std::string_view n) {
  if (auto p = phonemeFromName(n)) return one(*p);
  if (auto d = splitDiphthong(n)) return {{(*d)[0], (*d)[1]}, false};
  return {};
}

PhoneMapping mapCmu(std::string label) {
  int stress = -1;
  if (!label.empty() && std::isdigit(static_cast<unsigned char>(label.back()))) {
    stress = label.back() - '0';
    label.pop_back();
  }
  std::string n = toLowerAscii(label);
  if (n == "ah" && stress == 0) return one(P::Ax);  // unstressed AH is the schwa
  if (n == "sil" || n == "sp") return one(P::Sil);
  if (n == "ax" || n == "pau" || n == "q") return {};
  return thesisOrDiphthong(n);
}

PhoneMapping mapFlite(const std::string& label) {
  std::string n = toLowerAscii(label);
  if (n == "pau" || n == "sil" || n == "h#") return one(P::Sil);
  if (n == "axr") return {{P::Ax, P::R}, false};
  if (n == "q") return {};
  return thesisOrDiphthong(n);
}

PhoneMapping mapTimit(const std::string& label) {
  std::string n = toLowerAscii(label);
  static const std::pair<const char*, Phoneme> closures[] = {{"bcl", P::B}, {"dcl", P::D}, {"gcl", P::G},
                                                             {"pcl", P::P}, {"tcl", P::T}, {"kcl", P::K}};
  for (auto [c, p] : closures)
    if (n == c) return {{p}, true};
  if (n == "h#" || n == "pau" || n == "epi") return one(P::Sil);
  if (n == "dx") return one(P::D);   // flap: alveolar tap, seen as t/d
  if (n == "nx") return one(P::N);   // nasal flap
  if (n == "hv") return one(P::Hh);  // voiced h
  if (n == "ux") return one(P::Uw);  // fronted u
  if (n == "ix") return one(P::Ih);  // reduced i
  if (n == "ax-h") return one(P::Ax);
  if (n == "axr") return {{P::Ax, P::R}, false};
  if (n == "eng") return {{P::Ax, P::Ng}, false};
  if (n == "sil") return {};
  return thesisOrDiphthong(n);
}

bool stopReleasedBy(Phoneme closureStop, Phoneme next) {
  if (closureStop == next) return true;
  // TIMIT marks the closure of affricates with tcl/dcl.
  return (closureStop == P::T && next == P::Ch) || (closureStop == P::D && next == P::Jh);
}

}  // namespace

std::string_view phoneSetName(PhoneSet set) {
  switch (set) {
    case PhoneSet::Thesis:
      return "thesis";
    case PhoneSet::Cmu:
      return "cmu";
    case PhoneSet::Flite:
      return "flite";
    case PhoneSet::Timit:
      return "timit";
  }
  return "?";
}

std::optional<PhoneSet> phoneSetFromName(std::string_view name) {
  std::string n = toLowerAscii(name);
  if (n == "thesis" || n == "darpabet") return PhoneSet::Thesis;
  if (n == "cmu" || n == "cmudict" || n == "arpabet") return PhoneSet::Cmu;
  if (n == "flite") return PhoneSet::Flite;
  if (n == "timit") return PhoneSet::Timit;
  return std::nullopt;
}

PhoneMapping mapPhone(PhoneSet set, std::string_view label) {
  std::string l(trim(label));
  if (l.empty()) return {};
  switch (set) {
    case PhoneSet::Thesis: {
      std::string n = toLowerAscii(l);
      if (n == "sil") return one(P::Sil);
      return thesisOrDiphthong(n);
    }
    case PhoneSet::Cmu:
      return mapCmu(l);
    case PhoneSet::Flite:
      return mapFlite(l);
    case PhoneSet::Timit:
      return mapTimit(l);
  }
  return {};
}

PhoneSet guessPhoneSet(const Tier& phones) {
  bool upper = false, digits = false, pau = false;
  for (const auto& iv : phones.intervals) {
    std::string n = toLowerAscii(iv.text);
    if (n == "h#" || n == "bcl" || n == "dcl" || n == "gcl" || n == "pcl" || n == "tcl" || n == "kcl" || n == "epi")
      return PhoneSet::Timit;
    if (n == "pau" || n == "axr") pau = true;
    for (char c : iv.text) {
      if (c >= 'A' && c <= 'Z') upper = true;
      if (c >= '0' && c <= '9') digits = true;
    }
  }
  if (pau) return PhoneSet::Flite;
  // The thesis files write silence as SIL: upper case alone does not make a label CMU.
  bool upperBeyondSil = false;
  for (const auto& iv : phones.intervals)
    if (toLowerAscii(iv.text) != "sil")
      for (char c : iv.text) upperBeyondSil = upperBeyondSil || (c >= 'A' && c <= 'Z');
  if (digits || (upper && upperBeyondSil)) return PhoneSet::Cmu;
  return PhoneSet::Thesis;
}

namespace {
/// The DARPAbet name of the diphthong two units stand for.
std::string diphthongName(const std::array<Phoneme, 2>& u) {
  for (const char* d : {"aw", "ay", "ey", "oy", "el", "en", "em", "er"})
    if (auto s = splitDiphthong(d); s && (*s)[0] == u[0] && (*s)[1] == u[1]) return d;
  if (u[0] == Phoneme::Ax && u[1] == Phoneme::Ng) return "en";  // TIMIT eng
  return std::string(phonemeName(u[0])) + std::string(phonemeName(u[1]));
}
}  // namespace

ThesisPhoneTier toThesisPhones(const Tier& phones, PhoneSet from, bool splitDiphthongs) {
  ThesisPhoneTier out{Tier::intervalTier(phones.name), {}};
  auto& dst = out.tier.intervals;
  auto push = [&](TimeRange r, std::string text) {
    if (text == "sil" && !dst.empty() && dst.back().text == "sil" && dst.back().range.end >= r.begin - Seconds(1e-9)) {
      dst.back().range.end = r.end;
      return;
    }
    dst.push_back({r, std::move(text)});
  };
  const auto& src = phones.intervals;
  for (size_t i = 0; i < src.size(); ++i) {
    PhoneMapping m = mapPhone(from, src[i].text);
    if (!m.known()) {
      if (std::find(out.unknownLabels.begin(), out.unknownLabels.end(), src[i].text) == out.unknownLabels.end())
        out.unknownLabels.push_back(src[i].text);
      push(src[i].range, src[i].text);
      continue;
    }
    if (m.closure) {
      // Join the closure to the release right after it.
      if (i + 1 < src.size() && src[i + 1].range.begin <= src[i].range.end + Seconds(1e-6)) {
        PhoneMapping next = mapPhone(from, src[i + 1].text);
        if (next.known() && !next.closure && next.units.size() == 1 && stopReleasedBy(m.units[0], next.units[0])) {
          push({src[i].range.begin, src[i + 1].range.end}, std::string(phonemeName(next.units[0])));
          ++i;
          continue;
        }
      }
      push(src[i].range, std::string(phonemeName(m.units[0])));
      continue;
    }
    if (m.units.size() == 2 && !splitDiphthongs) {
      push(src[i].range, diphthongName({m.units[0], m.units[1]}));
    } else if (m.units.size() == 2) {
      Seconds mid = src[i].range.center();
      push({src[i].range.begin, mid}, std::string(phonemeName(m.units[0])));
      push({mid, src[i].range.end}, std::string(phonemeName(m.units[1])));
    } else {
      push(src[i].range, std::string(phonemeName(m.units[0])));
    }
  }
  return out;
}

}  // namespace thead::core
