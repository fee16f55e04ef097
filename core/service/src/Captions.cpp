// Captions: the feed's words matched to the TTS's spoken (normalized) words, grouped into WebVTT cues.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "ServiceUtil.h"
#include "thead/base/Text.h"
#include "thead/service/Newscast.h"

namespace thead::core {

namespace {

/// Letters and digits, lower case (apostrophes and punctuation dropped): "It's," -> "its".
std::string keyOf(std::string_view word) {
  std::string k;
  for (unsigned char c : word)
    if (std::isalnum(c)) k += static_cast<char>(std::tolower(c));
  return k;
}

bool lettersOnly(const std::string& k) {
  return !k.empty() && std::all_of(k.begin(), k.end(), [](unsigned char c) { return std::isalpha(c); });
}

/// Whether a written word ends a sentence: a full stop, question or exclamation mark, not after
/// an abbreviation ("Dr.", "U.S.") or an initial.
bool endsSentence(const std::string& word) {
  if (word.empty() || std::string(".!?").find(word.back()) == std::string::npos) return false;
  if (word.back() != '.') return true;
  const std::string stem = word.substr(0, word.size() - 1);
  static const char* kAbbreviations[] = {"Dr",  "Mr",  "Mrs",  "Ms",  "St",  "Prof", "Inc", "Ltd",
                                         "Jr",  "Sr",  "vs",   "etc", "Mt",  "No",   "Gen", "Sen",
                                         "Rep", "Gov", "Capt", "Lt",  "Col", "Co",   "Corp"};
  for (const char* a : kAbbreviations)
    if (stem == a) return false;
  if (stem.size() == 1 && std::isupper(static_cast<unsigned char>(stem[0]))) return false;  // an initial
  return stem.find('.') == std::string::npos;                                               // "U.S.", "e.g."
}

struct Spoken {
  std::string key;
  double begin, end;
};

struct TimedToken {
  std::string text;
  double begin = -1, end = -1;  ///< -1: no spoken word of its own (punctuation)
};

/// Matches each written token to the spoken words it became, in order.
std::vector<TimedToken> timeTokens(std::string_view text, const std::vector<Spoken>& spoken) {
  std::vector<TimedToken> tokens;
  for (auto w : splitWhitespace(text)) tokens.push_back({std::string(w)});
  constexpr size_t kLookahead = 12;  // spoken words a number or an abbreviation may become
  size_t j = 0;
  for (size_t k = 0; k < tokens.size() && j < spoken.size(); ++k) {
    const std::string key = keyOf(tokens[k].text);
    if (key.empty()) continue;
    // The written word as the next one, two or three spoken words, or after one or two spoken
    // words that belong to the word before it ("&" said as "and").
    auto matchAt = [&](size_t at) -> size_t {
      std::string joined;
      for (size_t m = 0; m < 3 && at + m < spoken.size(); ++m) {
        joined += spoken[at + m].key;
        if (joined == key) return m + 1;
      }
      return 0;
    };
    size_t taken = 0, skip = 0;
    for (; skip <= 2 && j + skip < spoken.size(); ++skip)
      if ((taken = matchAt(j + skip)) > 0) break;
    if (taken > 0 && skip > 0) {
      if (k > 0) {
        TimedToken& before = tokens[k - 1];
        if (before.begin < 0) before.begin = spoken[j].begin;
        before.end = spoken[j + skip - 1].end;
      }
      j += skip;
    }
    if (taken == 0) {
      // Said otherwise ("25" as "twenty five", "Dr." as "doctor"): every spoken word up to the
      // next written word's, at least one.
      std::string nextKey;
      for (size_t n = k + 1; n < tokens.size() && nextKey.empty(); ++n) nextKey = keyOf(tokens[n].text);
      taken = 1;
      if (lettersOnly(nextKey))
        for (size_t m = 1; m < kLookahead && j + m < spoken.size(); ++m)
          if (spoken[j + m].key == nextKey) {
            taken = m;
            break;
          }
    }
    tokens[k].begin = spoken[j].begin;
    tokens[k].end = spoken[j + taken - 1].end;
    j += taken;
  }
  return tokens;
}

std::string vttTime(double s) {
  const long ms = std::lround(std::max(0.0, s) * 1000);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld.%03ld", ms / 3600000, ms / 60000 % 60, ms / 1000 % 60, ms % 1000);
  return buf;
}

}  // namespace

std::vector<CaptionCue> captionCues(std::string_view text, const Tier& spokenWords, size_t maxChars) {
  std::vector<Spoken> spoken;
  for (const auto& i : spokenWords.intervals)
    if (!isSilenceLabel(i.text) && !keyOf(i.text).empty())
      spoken.push_back({keyOf(i.text), i.range.begin.count(), i.range.end.count()});
  std::vector<TimedToken> tokens = timeTokens(text, spoken);
  // Tokens without a spoken word of their own take the time where the one before ended.
  double last = spoken.empty() ? 0 : spoken.front().begin;
  for (auto& t : tokens) {
    if (t.begin < 0) t.begin = t.end = last;
    last = t.end;
  }
  // Phrases: cut at sentence ends and at pauses; each then split into cues of about equal
  // length, none over maxChars (so that no word is left alone on a cue of its own).
  constexpr double kPauseCut = 0.3;  // s: a pause this long at a comma starts a new phrase
  std::vector<std::vector<const TimedToken*>> phrases(1);
  for (size_t k = 0; k < tokens.size(); ++k) {
    if (!phrases.back().empty()) {
      const TimedToken& prev = *phrases.back().back();
      const bool pauseAtPunctuation =
          tokens[k].begin - prev.end > kPauseCut && std::string(",;:").find(prev.text.back()) != std::string::npos;
      if (endsSentence(prev.text) || pauseAtPunctuation) phrases.emplace_back();
    }
    phrases.back().push_back(&tokens[k]);
  }
  std::vector<CaptionCue> cues;
  for (const auto& phrase : phrases) {
    if (phrase.empty()) continue;
    size_t length = phrase.size() - 1;
    for (const TimedToken* t : phrase) length += t->text.size();
    const size_t pieces = (length + maxChars - 1) / maxChars;
    const size_t target = (length + pieces - 1) / pieces;
    CaptionCue cue;
    for (size_t k = 0; k < phrase.size(); ++k) {
      const TimedToken& t = *phrase[k];
      if (cue.text.empty()) {
        cue.begin = Seconds(t.begin);
        cue.text = t.text;
      } else {
        cue.text += " " + t.text;
      }
      cue.end = Seconds(std::max(t.end, cue.begin.count()));
      const bool last = k + 1 == phrase.size();
      const bool nextOverflows = !last && cue.text.size() + 1 + phrase[k + 1]->text.size() > maxChars;
      if (last || cue.text.size() >= target || nextOverflows) {
        cues.push_back(cue);
        cue = {};
      }
    }
  }
  // Each cue shown at least kMinimum, never into the next one.
  constexpr double kMinimum = 0.5;
  for (size_t i = 0; i < cues.size(); ++i) {
    double end = std::max(cues[i].end.count(), cues[i].begin.count() + kMinimum);
    if (i + 1 < cues.size()) end = std::min(end, cues[i + 1].begin.count());
    cues[i].end = Seconds(std::max(end, cues[i].begin.count() + 0.001));
  }
  return cues;
}

std::string webVtt(const std::vector<CaptionCue>& cues) {
  std::string out = "WEBVTT\n\n";
  for (size_t i = 0; i < cues.size(); ++i) {
    const std::string text = service_util::escapedXml(cues[i].text, false);
    out += std::to_string(i + 1) + "\n" + vttTime(cues[i].begin.count()) + " --> " + vttTime(cues[i].end.count()) +
           "\n" + text + "\n\n";
  }
  return out;
}

}  // namespace thead::core
