#include "thead/speech/Aligner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "BoundaryRefiner.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/phonetics/Lexicon.h"
#include "thead/phonetics/PhoneSet.h"
#include "thead/phonetics/Syllabifier.h"
#include "thead/speech/AlignmentEvaluation.h"
#include "thead/speech/BoundaryModel.h"
#include "thead/speech/LetterToSound.h"

extern "C" {
#include <pocketsphinx.h>
}

namespace thead::core {
namespace {

using CmuPron = std::vector<std::string>;  // CMU phones, upper case, no stress

/// CMUdict with its own phone names (the decoder's units).
const std::map<std::string, std::vector<CmuPron>>& rawCmudict(const std::filesystem::path& path) {
  static std::mutex m;
  static std::map<std::filesystem::path, std::map<std::string, std::vector<CmuPron>>> cache;
  std::lock_guard<std::mutex> lock(m);
  auto it = cache.find(path);
  if (it != cache.end()) return it->second;
  auto& dict = cache[path];
  const std::string text = readTextFile(path).utf8;
  forEachCmudictEntry(text, path, [&](std::string_view word, const std::vector<std::string_view>& phones, int) {
    CmuPron pron;
    for (std::string_view p : phones) {
      std::string ph(p);
      while (!ph.empty() && std::isdigit(static_cast<unsigned char>(ph.back()))) ph.pop_back();
      pron.push_back(ph);
    }
    dict[normalizeWord(word)].push_back(std::move(pron));
  });
  return dict;
}

/// A decoded path: phones ("sil" for silence) with their word indices (-1 for silence).
struct Decoded {
  std::vector<LabelInterval> phones;
  std::vector<long> owner;
};

/// One PocketSphinx decoder: its configuration and the phone-words added to its dictionary.
struct Decoder {
  cmd_ln_t* config = nullptr;
  ps_decoder_t* ps = nullptr;
  std::set<std::string> added;
  double frameSeconds = 0.005, shiftSeconds = 0;
  Decoder() = default;
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  ~Decoder() {
    if (ps) ps_free(ps);
    if (config) cmd_ln_free_r(config);
  }
  /// The token for phone `ph` of word number `w`: unique, so the result tells which is which.
  std::string token(size_t w, const std::string& ph) {
    std::string t = "w" + std::to_string(w) + "_" + toLowerAscii(ph);
    if (added.insert(t).second) ps_add_word(ps, t.c_str(), ph.c_str(), FALSE);
    return t;
  }
};

/// A decoder at `framesPerSecond` with these beams. Throws DataError when PocketSphinx refuses.
std::unique_ptr<Decoder> makeDecoder(const AlignOptions& o, int framesPerSecond, double beam, double wordBeam) {
  auto d = std::make_unique<Decoder>();
  char b[32], wb[32], frate[16];
  std::snprintf(frate, sizeof frate, "%d", framesPerSecond);
  std::snprintf(b, sizeof b, "%g", beam);
  std::snprintf(wb, sizeof wb, "%g", wordBeam);
  d->config = cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", o.acousticModel.c_str(), "-dict", o.dictionary.c_str(),
                          "-logfn", "/dev/null", "-beam", b, "-pbeam", b, "-wbeam", wb, "-fsgusefiller", "no",
                          "-bestpath", "no", "-remove_noise", "no", "-remove_silence", "no", "-frate", frate, nullptr);
  if (!d->config) throw DataError("PocketSphinx rejected its configuration");
  d->ps = ps_init(d->config);
  if (!d->ps) throw DataError("PocketSphinx could not load its model", ErrorContext::inFile(o.acousticModel));
  ps_add_word(d->ps, "sp", "SIL", FALSE);
  d->frameSeconds = 1.0 / framesPerSecond;
  d->shiftSeconds = o.boundaryShiftSeconds >= 0 ? o.boundaryShiftSeconds : 0.0128 - d->frameSeconds / 2;
  return d;
}

/// A long recording's decoder (AlignOptions::longSeconds): 100 frames a second and beams wide
/// enough that the path through minutes of speech survives (at a sentence's 200 frames, 1e-60
/// and 1e-40 a 10-minute recording lost it: no alignment found).
constexpr int kWholeFramesPerSecond = 100;
constexpr double kWholeBeam = 1e-100, kWholeWordBeam = 1e-80;

}  // namespace

std::string transcriptWords(std::string_view text) {
  auto f = splitWhitespace(text);
  if (f.size() > 2 && parseInt(f[0]) && parseInt(f[1])) return std::string(text.substr(text.find(f[2])));
  return std::string(text);
}

bool AlignOptions::isValid(std::string* why) const {
  if (framesPerSecond != 100 && framesPerSecond != 200) {
    if (why) *why = "framesPerSecond must be 100 or 200";
    return false;
  }
  if (maxPronunciations < 1) {
    if (why) *why = "maxPronunciations must be at least 1";
    return false;
  }
  if (!(longSeconds >= 0)) {
    if (why) *why = "longSeconds must be 0 or more";
    return false;
  }
  return true;
}

struct Aligner::Impl {
  AlignOptions options;
  std::unique_ptr<Decoder> fine;   // options.framesPerSecond and beams
  std::unique_ptr<Decoder> whole;  // for long recordings (kWholeFramesPerSecond), made when first needed
  BoundaryModel boundaryModel;

  /// One word's alternatives in JSGF: ( ( p1 p2 ... ) | ( ... ) ).
  static std::string wordRule(Decoder& d, size_t i, const std::vector<CmuPron>& alternatives) {
    std::string body = "(";
    for (size_t k = 0; k < alternatives.size(); ++k) {
      body += k ? " | (" : " (";
      for (const auto& ph : alternatives[k]) body += " " + d.token(i, ph);
      body += " )";
    }
    return body + " )";
  }

  /// Decodes the recording (16 kHz samples) against the words in order: [sp] word1 [sp] word2
  /// ... [sp].
  Decoded decode(Decoder& d, const std::vector<int16_t>& pcm, const std::vector<std::vector<CmuPron>>& prons) {
    const std::string sil = options.optionalSilence ? " [ sp ]" : "";
    std::string body = "[ sp ]";
    for (size_t i = 0; i < prons.size(); ++i)
      body += " " + wordRule(d, i, prons[i]) + (i + 1 < prons.size() ? sil : std::string(" [ sp ]"));
    const std::string grammar = "#JSGF V1.0;\ngrammar align;\npublic <s> = " + body + " ;\n";
    ps_add_word(d.ps, "sp", "SIL", TRUE);  // refresh the search with the words added
    if (ps_set_jsgf_string(d.ps, "align", grammar.c_str()) < 0 || ps_set_search(d.ps, "align") < 0)
      throw DataError("PocketSphinx rejected the alignment grammar");
    ps_start_utt(d.ps);
    ps_process_raw(d.ps, pcm.data(), pcm.size(), FALSE, TRUE);
    ps_end_utt(d.ps);
    // The path back: phone tokens "w{i}_{ph}" and "sp", in order, each with its word.
    Decoded out;
    for (ps_seg_t* seg = ps_seg_iter(d.ps); seg; seg = ps_seg_next(seg)) {
      const char* word = ps_seg_word(seg);
      int sf = 0, ef = 0;
      ps_seg_frames(seg, &sf, &ef);
      if (!word || sf < 0 || ef < sf) continue;  // the grammar's empty transitions
      const std::string w = word;
      const TimeRange r{Seconds(sf == 0 ? 0.0 : sf * d.frameSeconds + d.shiftSeconds),
                        Seconds((ef + 1) * d.frameSeconds + d.shiftSeconds)};
      const size_t us = w.find('_');
      const bool isPhone = w[0] == 'w' && us != std::string::npos;
      out.phones.push_back({r, isPhone ? w.substr(us + 1) : std::string("sil")});
      out.owner.push_back(isPhone ? std::stol(w.substr(1, us - 1)) : -1);
    }
    return out;
  }
};

Aligner::Aligner(const AlignOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.isValid(&why)) throw DataError(why);
  if (!std::filesystem::exists(options.acousticModel / "mdef"))
    throw IoError("PocketSphinx acoustic model not found (install pocketsphinx-en-us)",
                  ErrorContext::inFile(options.acousticModel));
  if (!std::filesystem::exists(options.dictionary))
    throw IoError("pronunciation dictionary not found", ErrorContext::inFile(options.dictionary));
  impl_->options = options;
  if (options.refineLearned) {
    impl_->boundaryModel =
        options.boundaryModel.empty()
            ? BoundaryModel::builtin(options.speech)
            : BoundaryModel::parse(readTextFile(options.boundaryModel).utf8, options.boundaryModel.string());
  }
  impl_->fine = makeDecoder(options, options.framesPerSecond, options.beam, options.wordBeam);
}

Aligner::~Aligner() = default;

AlignResult Aligner::align(const AudioBuffer& input, std::string_view transcript) {
  Impl& m = *impl_;
  AlignResult result;
  AudioBuffer audio = resample(input, 16000, 1);
  if (audio.frameCount() == 0) throw DataError("the audio is empty");
  double peak = 0;
  for (float s : audio.samples) peak = std::max(peak, std::abs(static_cast<double>(s)));
  if (peak < 1e-4) throw DataError("the audio is silent");

  // Words and their pronunciations.
  std::vector<std::string> words = tokenizeWords(transcript);
  if (words.empty()) throw DataError("the transcript has no words");
  const auto& dict = rawCmudict(m.options.dictionary);
  std::vector<std::vector<CmuPron>> prons;
  size_t minPhones = 0;
  for (const auto& w : words) {
    std::string key = normalizeWord(w);
    std::vector<CmuPron> ps;
    if (auto it = dict.find(key); it != dict.end()) ps = it->second;
    if (ps.empty()) {
      CmuPron lts = lettersToSoundCmu(key);
      if (lts.empty()) throw DataError("cannot pronounce the word \"" + w + "\"");
      ps.push_back(lts);
      result.lettersToSound.push_back(w);
    }
    if (static_cast<int>(ps.size()) > m.options.maxPronunciations) ps.resize(m.options.maxPronunciations);
    size_t shortest = ps.front().size();
    for (const auto& p : ps) shortest = std::min(shortest, p.size());
    minPhones += shortest;
    prons.push_back(std::move(ps));
  }
  const double kFrame = m.options.frameSeconds();
  double needed = minPhones * std::max(m.options.minPhoneSeconds, 3 * kFrame);  // 3 HMM states a phone
  if (audio.duration().count() < needed)
    throw DataError("the audio (" + formatSeconds(audio.duration().count()) + " s) is too short for the transcript (" +
                    std::to_string(minPhones) + " phones need at least " + formatSeconds(needed) + " s)");

  std::vector<int16_t> pcm(audio.samples.size());
  for (size_t i = 0; i < pcm.size(); ++i)
    pcm[i] = static_cast<int16_t>(std::clamp(std::lround(audio.samples[i] * 32767.0f), -32768L, 32767L));

  // One pass through the whole recording; a long one at 100 frames a second with wide beams.
  const bool isLong = audio.duration().count() > m.options.longSeconds;
  if (isLong && !m.whole) m.whole = makeDecoder(m.options, kWholeFramesPerSecond, kWholeBeam, kWholeWordBeam);
  const Decoded path = m.decode(isLong ? *m.whole : *m.fine, pcm, prons);
  Tier phones = Tier::intervalTier(std::string(tier_names::kPhones));
  std::vector<long> owner;  // word index of each phone, -1 for silence
  for (size_t k = 0; k < path.phones.size(); ++k) {
    TimeRange r = path.phones[k].range;
    if (!phones.intervals.empty()) r.begin = phones.intervals.back().range.end;  // contiguous
    if (r.duration().count() <= 0) continue;
    phones.intervals.push_back({r, path.phones[k].text});
    owner.push_back(path.owner[k]);
  }
  if (std::none_of(owner.begin(), owner.end(), [](long o) { return o >= 0; }))
    throw DataError("no alignment found (does the transcript match the audio?)");
  // The end of the audio is silence where the path stops short of it.
  Seconds end = audio.duration();
  if (phones.intervals.back().range.end < end) {
    if (phones.intervals.back().text == "sil") {
      phones.intervals.back().range.end = end;
    } else {
      phones.intervals.push_back({{phones.intervals.back().range.end, end}, "sil"});
      owner.push_back(-1);
    }
  }
  phones.intervals.back().range.end = end;
  // Refine on the signal, then words from their phones.
  detail::RefineOptions ro;
  ro.silence = m.options.refineSilence;
  ro.spectral = m.options.refineSpectral;
  if (ro.silence || ro.spectral) detail::refineBoundaries(phones, audio, ro);
  result.decoderPhones = phones;
  if (m.options.refineLearned) m.boundaryModel.refine(phones, boundaryCepstra(audio));
  if (!m.options.classShifts.empty()) {
    auto& iv = phones.intervals;
    for (size_t k = 1; k < iv.size(); ++k) {
      PhoneMapping pm = mapPhone(PhoneSet::Cmu, iv[k].text);
      std::string cls = pm.known()
                            ? phoneClass(iv[k].text == "sil" ? "sil" : std::string(phonemeName(pm.units.front())))
                            : std::string("vowel");
      if (pm.known() && pm.units.size() == 2) cls = "vowel";  // diphthongs
      auto it = m.options.classShifts.find(cls);
      if (it == m.options.classShifts.end()) continue;
      Seconds t = iv[k].range.begin + Seconds(it->second);
      const Seconds minPhone(0.01);
      t = std::clamp(t, iv[k - 1].range.begin + minPhone, iv[k].range.end - minPhone);
      if (iv[k - 1].range.begin + minPhone >= iv[k].range.end - minPhone) continue;
      iv[k - 1].range.end = t;
      iv[k].range.begin = t;
    }
  }
  Tier wordTier = Tier::intervalTier(std::string(tier_names::kWords));
  for (size_t i = 0; i < phones.intervals.size();) {
    long wi = owner[i];
    if (wi < 0) {
      ++i;
      continue;
    }
    TimeRange r = phones.intervals[i].range;
    while (i < phones.intervals.size() && owner[i] == wi) r.end = phones.intervals[i++].range.end;
    if (static_cast<size_t>(wi) < words.size()) wordTier.intervals.push_back({r, words[wi]});
  }
  if (wordTier.intervals.size() != words.size())
    throw DataError("the alignment lost words (found " + std::to_string(wordTier.intervals.size()) + " of " +
                    std::to_string(words.size()) + ")");
  ThesisPhoneTier mapped = toThesisPhones(phones, PhoneSet::Cmu);
  result.timeline.extent = {Seconds(0.0), end};
  Tier syl = syllabifyTier(mapped.tier, wordTier, PhoneSet::Thesis);
  result.timeline.tiers = {mapped.tier, syl, wordTier};
  if (auto p = result.timeline.problem()) throw DataError("internal: inconsistent alignment: " + *p);
  return result;
}

}  // namespace thead::core
