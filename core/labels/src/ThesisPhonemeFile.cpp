// The phoneme file of the thesis (Fig. 2.15):
//
//   separator : file s101_279.ar
//   1.090000 : SIL : sil : <SIL>        silence, ending at 1.09 s
//   1.160000 : dh : :                   a phone ending at 1.16 s
//   1.220000 : ih : 1 : the             ends syllable 1 of its word, and the word "the"
//   - : : 0 :                           end of sentence syllable 0
//
// Column 1 is the end time in seconds (a phone starts where the one before ends, the first at
// 0); column 3 is the syllable number within the word on the phone that ends a syllable; on
// "-" lines it is the syllable number within the sentence. Column 4 is the word on the phone
// that ends it.

#include <cstdio>

#include "Formats.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core::detail {
namespace {

std::string fmtTime(Seconds t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", t.count());
  return buf;
}

}  // namespace

LabelTimeline parseThesis(std::string_view utf8, const std::filesystem::path& path) {
  Tier phones = Tier::intervalTier(std::string(tier_names::kPhones));
  Tier syllables = Tier::intervalTier(std::string(tier_names::kSyllables));
  Tier words = Tier::intervalTier(std::string(tier_names::kWords));
  Seconds prevEnd{0.0};
  Seconds syllableStart{0.0}, wordStart{0.0};
  std::string syllableText;
  bool syllableOpen = false, wordOpen = false;
  int lineNo = 0;

  auto closeSyllable = [&](Seconds end) {
    if (syllableOpen && end > syllableStart) syllables.intervals.push_back({{syllableStart, end}, syllableText});
    syllableOpen = false;
    syllableText.clear();
  };

  for (std::string_view raw : splitLines(utf8)) {
    ++lineNo;
    std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    auto fields = splitOn(line, ':');
    for (auto& f : fields) f = trim(f);
    auto fail = [&](const std::string& what) {
      throw DataError("phoneme file: " + what + " in \"" + std::string(line) + "\"",
                      ErrorContext::atLine(path, lineNo));
    };
    if (fields[0] == "separator") continue;
    if (fields.size() < 2) fail("expected \"end_time : phone : syllable : word\"");
    if (fields[0] == "-") {  // sentence-level syllable marker
      if (fields.size() > 2 && !fields[2].empty() && !parseInt(fields[2]))
        fail("syllable number is not a whole number");
      closeSyllable(prevEnd);
      continue;
    }
    auto t = parseDouble(fields[0]);
    if (!t) fail("end time \"" + std::string(fields[0]) + "\" is not a number");
    Seconds end(*t);
    if (end < prevEnd) fail("end time goes backwards (previous phone ended at " + fmtTime(prevEnd) + ")");
    std::string phone(fields[1]);
    if (phone.empty()) fail("phone name is missing");
    std::string_view syl = fields.size() > 2 ? fields[2] : std::string_view{};
    std::string_view word = fields.size() > 3 ? fields[3] : std::string_view{};
    bool silence = isSilenceLabel(phone);
    if (end > prevEnd) phones.intervals.push_back({{prevEnd, end}, phone});
    if (silence) {
      closeSyllable(prevEnd);
      wordOpen = false;
      syllableOpen = false;
    } else {
      if (!syllableOpen) {
        syllableOpen = true;
        syllableStart = prevEnd;
      }
      if (!wordOpen) {
        wordOpen = true;
        wordStart = prevEnd;
      }
      if (!syllableText.empty()) syllableText += ' ';
      syllableText += phone;
      if (!syl.empty()) {
        if (!parseInt(syl)) fail("syllable number \"" + std::string(syl) + "\" is not a whole number");
        closeSyllable(end);
      }
      if (!word.empty()) {
        if (syllableOpen) closeSyllable(end);
        if (end > wordStart) words.intervals.push_back({{wordStart, end}, std::string(word)});
        wordOpen = false;
      }
    }
    prevEnd = end;
  }
  closeSyllable(prevEnd);
  if (phones.intervals.empty()) throw DataError("phoneme file has no phone lines", ErrorContext::inFile(path));

  LabelTimeline tl;
  tl.extent = {Seconds(0.0), prevEnd};
  tl.tiers.push_back(std::move(phones));
  if (!syllables.intervals.empty()) tl.tiers.push_back(std::move(syllables));
  if (!words.intervals.empty()) tl.tiers.push_back(std::move(words));
  return tl;
}

std::string formatThesis(const LabelTimeline& tl, const std::string& fileLabel) {
  const Tier* phones = tl.phones();
  if (!phones || phones->intervals.empty())
    throw DataError("the thesis phoneme file needs a phone tier (named \"phones\"); this timeline has none");
  const Tier* words = tl.words();
  const Tier* syllables = tl.syllables();

  // Phones with gaps filled as silence.
  std::vector<LabelInterval> seq;
  Seconds t = std::min(tl.extent.begin, phones->intervals.front().range.begin);
  if (t.count() > 0) t = Seconds(0.0);
  for (const auto& iv : phones->intervals) {
    if (iv.range.begin > t + Seconds(1e-6)) seq.push_back({{t, iv.range.begin}, "SIL"});
    seq.push_back(iv);
    t = iv.range.end;
  }
  if (tl.extent.end > t + Seconds(1e-6)) seq.push_back({{t, tl.extent.end}, "SIL"});

  // Which phone ends each word / syllable: the speech phone whose end is nearest to the item's
  // end among those overlapping it.
  auto attach = [&](const Tier* tier, std::vector<int>& endsAt) {
    endsAt.assign(seq.size(), -1);
    if (!tier) return;
    for (size_t k = 0; k < tier->intervals.size(); ++k) {
      const auto& item = tier->intervals[k];
      int best = -1;
      double bestDist = 1e300;
      for (size_t i = 0; i < seq.size(); ++i) {
        if (isSilenceLabel(seq[i].text)) continue;
        if (seq[i].range.end <= item.range.begin || seq[i].range.begin >= item.range.end) continue;
        double d = std::abs((seq[i].range.end - item.range.end).count());
        if (d < bestDist) {
          bestDist = d;
          best = static_cast<int>(i);
        }
      }
      if (best >= 0) endsAt[best] = static_cast<int>(k);
    }
  };
  std::vector<int> wordEnd, sylEnd;
  attach(words, wordEnd);
  attach(syllables, sylEnd);

  std::string o = "separator : file " + fileLabel + "\n";
  int sentenceSyllable = 0, wordSyllable = 0;
  for (size_t i = 0; i < seq.size(); ++i) {
    const auto& iv = seq[i];
    if (isSilenceLabel(iv.text)) {
      o += fmtTime(iv.range.end) + " : SIL : sil : <SIL>\n";
      wordSyllable = 0;
      continue;
    }
    bool endsWord = wordEnd[i] >= 0;
    // Without a syllable tier, each word counts as one syllable.
    bool endsSyllable = syllables ? (sylEnd[i] >= 0 || endsWord) : endsWord;
    o += fmtTime(iv.range.end) + " : " + iv.text + " :";
    if (endsSyllable) o += " " + std::to_string(++wordSyllable);
    o += " :";
    if (endsWord) o += " " + words->intervals[wordEnd[i]].text;
    o += "\n";
    if (endsSyllable) o += "- : : " + std::to_string(sentenceSyllable++) + " :\n";
    if (endsWord) wordSyllable = 0;
  }
  return o;
}

}  // namespace thead::core::detail
