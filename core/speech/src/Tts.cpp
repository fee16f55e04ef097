#include "thead/speech/Tts.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/phonetics/Lexicon.h"
#include "thead/phonetics/PhoneSet.h"

extern "C" {
#include <flite/flite.h>
cst_voice* register_cmu_us_kal16(const char* voxdir);
cst_voice* register_cmu_us_slt(const char* voxdir);
cst_voice* register_cmu_us_rms(const char* voxdir);
cst_voice* register_cmu_us_awb(const char* voxdir);
}

namespace thead::core {
namespace {

std::mutex& fliteMutex() {
  static std::mutex m;
  return m;
}

/// The voice, registered on first use. Call with fliteMutex held.
cst_voice* fliteVoice(TtsVoice v) {
  static bool initialized = false;
  if (!initialized) {
    flite_init();
    initialized = true;
  }
  static cst_voice* voices[4] = {nullptr, nullptr, nullptr, nullptr};
  int i = static_cast<int>(v);
  if (!voices[i]) {
    switch (v) {
      case TtsVoice::Kal16:
        voices[i] = register_cmu_us_kal16(nullptr);
        break;
      case TtsVoice::Slt:
        voices[i] = register_cmu_us_slt(nullptr);
        break;
      case TtsVoice::Rms:
        voices[i] = register_cmu_us_rms(nullptr);
        break;
      case TtsVoice::Awb:
        voices[i] = register_cmu_us_awb(nullptr);
        break;
    }
  }
  return voices[i];
}

struct UttDeleter {
  void operator()(cst_utterance* u) const { delete_utterance(u); }
};

std::string feat(const cst_item* item, const char* name) {
  return item_feat_present(item, name) ? item_feat_string(item, name) : std::string();
}

/// A segment of the utterance: Flite phone name and time range.
struct Seg {
  std::string name;
  Seconds begin, end;
};

/// Shifts every item at or after t (give or take eps: Flite's times are floats) by d.
void shiftFrom(LabelTimeline& tl, Seconds t, Seconds d, Seconds eps) {
  for (auto& tier : tl.tiers) {
    for (auto& iv : tier.intervals) {
      bool beginAfter = iv.range.begin >= t - eps;
      if (beginAfter) iv.range.begin += d;
      if (beginAfter || iv.range.end > t + eps) iv.range.end += d;
    }
    for (auto& p : tier.points)
      if (p.time >= t - eps) p.time += d;
  }
  tl.extent.end += d;
}

}  // namespace

std::string_view ttsVoiceName(TtsVoice voice) {
  switch (voice) {
    case TtsVoice::Kal16:
      return "kal16";
    case TtsVoice::Slt:
      return "slt";
    case TtsVoice::Rms:
      return "rms";
    case TtsVoice::Awb:
      return "awb";
  }
  return "?";
}

std::optional<TtsVoice> ttsVoiceFromName(std::string_view name) {
  std::string n = toLowerAscii(name);
  for (TtsVoice v : {TtsVoice::Kal16, TtsVoice::Slt, TtsVoice::Rms, TtsVoice::Awb})
    if (ttsVoiceName(v) == n) return v;
  return std::nullopt;
}

bool TtsOptions::isValid(std::string*) const { return true; }

namespace {

/// What Flite's utterance gives: the audio, the phone segments and the prosodic tiers.
struct FliteUtterance {
  AudioBuffer audio;
  std::vector<Seg> segs;
  std::vector<Seconds> tokenStarts;  // start of each plain-text token's first phone
  Seconds speechEnd{0.0};
  Tier words = Tier::intervalTier(std::string(tier_names::kWords));
  Tier syllables = Tier::intervalTier(std::string(tier_names::kSyllables));
  Tier stress = Tier::intervalTier(std::string(tts_tiers::kStress));
  Tier tones = Tier::pointTier(std::string(tts_tiers::kTones));
  Tier breaks = Tier::pointTier(std::string(tts_tiers::kBreaks));
};

/// A segment item's time range.
TimeRange segTimes(const cst_item* seg) {
  Seconds end(item_feat_float(seg, "end"));
  const cst_item* p = item_prev(item_as(seg, "Segment"));
  Seconds begin = p ? Seconds(item_feat_float(p, "end")) : Seconds(0.0);
  return TimeRange{begin, end};
}

void readWave(cst_utterance* utt, AudioBuffer& audio) {
  const cst_wave* wave = utt_wave(utt);
  audio.sampleRate = wave ? cst_wave_sample_rate(wave) : 16000;
  audio.channels = 1;
  if (wave) {
    int n = cst_wave_num_samples(wave);
    audio.samples.resize(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) audio.samples[static_cast<size_t>(i)] = wave->samples[i] / 32768.0f;
  }
}

void readSegments(cst_utterance* utt, std::vector<Seg>& segs) {
  Seconds prev{0.0};
  for (const cst_item* s = relation_head(utt_relation(utt, "Segment")); s; s = item_next(s)) {
    Seconds end(item_feat_float(s, "end"));
    segs.push_back({feat(s, "name"), prev, std::max(prev, end)});
    prev = segs.back().end;
  }
}

/// Words, syllables, stress and accents from the syllable structure.
void readSyllableStructure(cst_utterance* utt, FliteUtterance& u) {
  for (const cst_item* w = relation_head(utt_relation(utt, "SylStructure")); w; w = item_next(w)) {
    const cst_item* firstSyl = item_daughter(w);
    if (!firstSyl) continue;
    std::optional<TimeRange> wordRange;
    for (const cst_item* syl = firstSyl; syl; syl = item_next(syl)) {
      const cst_item* first = item_daughter(syl);
      if (!first) continue;
      const cst_item* last = item_last_daughter(syl);
      TimeRange r{segTimes(first).begin, segTimes(last).end};
      std::string label;
      Seconds nucleus = r.center();
      for (const cst_item* p = first; p; p = item_next(p)) {
        PhoneMapping m = mapPhone(PhoneSet::Flite, feat(p, "name"));
        for (Phoneme ph : m.units) label += (label.empty() ? "" : " ") + std::string(phonemeName(ph));
        if (!m.units.empty() && isVowel(m.units.front()) && nucleus == r.center()) nucleus = segTimes(p).center();
      }
      if (r.end > r.begin) {
        u.syllables.intervals.push_back({r, label.empty() ? "?" : label});
        u.stress.intervals.push_back({r, feat(syl, "stress") == "1" ? "1" : "0"});
      }
      std::string accent = feat(syl, "accent");
      if (!accent.empty()) u.tones.points.push_back({nucleus, accent});
      std::string endtone = feat(syl, "endtone");
      if (!endtone.empty()) u.tones.points.push_back({r.end, endtone});
      wordRange = wordRange ? TimeRange{wordRange->begin, r.end} : r;
    }
    if (wordRange && wordRange->end > wordRange->begin) u.words.intervals.push_back({*wordRange, feat(w, "name")});
  }
  std::sort(u.tones.points.begin(), u.tones.points.end(),
            [](const LabelPoint& a, const LabelPoint& b) { return a.time < b.time; });
}

/// Phrase breaks: Flite names phrases B (minor) and BB (major); the utterance's last phrase
/// always ends an intonational phrase (ToBI break 4). When Flite predicts no boundary tone
/// there, we add the usual one: H-H% after a question mark, L-L% otherwise.
void readPhrases(cst_utterance* utt, FliteUtterance& u) {
  for (const cst_item* ph = relation_head(utt_relation(utt, "Phrase")); ph; ph = item_next(ph)) {
    bool last = item_next(ph) == nullptr;
    const cst_item* lastWord = item_last_daughter(ph);
    if (!lastWord) continue;
    const cst_item* w = item_as(lastWord, "SylStructure");
    const cst_item* syl = w ? item_last_daughter(w) : nullptr;
    const cst_item* seg = syl ? item_last_daughter(syl) : nullptr;
    if (!seg) continue;
    Seconds end = segTimes(seg).end;
    u.breaks.points.push_back({end, (last || feat(ph, "name") == "BB") ? "4" : "3"});
    if (last && feat(syl, "endtone").empty()) {
      const cst_item* tok = relation_tail(utt_relation(utt, "Token"));
      std::string punc = tok ? feat(tok, "punc") : std::string();
      u.tones.points.push_back({end, punc.find('?') != std::string::npos ? "H-H%" : "L-L%"});
    }
  }
}

/// Token starts, for placing markers.
void readTokenStarts(cst_utterance* utt, FliteUtterance& u) {
  for (const cst_item* t = relation_head(utt_relation(utt, "Token")); t; t = item_next(t)) {
    const cst_item* w = item_daughter(t);
    const cst_item* sw = w ? item_as(w, "SylStructure") : nullptr;
    const cst_item* syl = sw ? item_daughter(sw) : nullptr;
    const cst_item* seg = syl ? item_daughter(syl) : nullptr;
    if (seg)
      u.tokenStarts.push_back(segTimes(seg).begin);
    else
      u.tokenStarts.push_back(u.tokenStarts.empty() ? Seconds(0.0) : u.tokenStarts.back());
  }
}

/// Flite on the plain text (one utterance at a time: Flite is not thread-safe).
FliteUtterance runFlite(const std::string& text, TtsVoice voiceKind) {
  FliteUtterance u;
  std::lock_guard<std::mutex> lock(fliteMutex());
  cst_voice* voice = fliteVoice(voiceKind);
  if (!voice) throw DataError("the Flite voice " + std::string(ttsVoiceName(voiceKind)) + " is not available");
  std::string plain(trim(text));
  if (plain.empty()) plain = " ";
  std::unique_ptr<cst_utterance, UttDeleter> utt(flite_synth_text(plain.c_str(), voice));
  if (!utt) throw DataError("Flite could not synthesize the text");
  readWave(utt.get(), u.audio);
  readSegments(utt.get(), u.segs);
  readSyllableStructure(utt.get(), u);
  readPhrases(utt.get(), u);
  readTokenStarts(utt.get(), u);
  u.speechEnd = u.words.intervals.empty() ? Seconds(0.0) : u.words.intervals.back().range.end;
  return u;
}

/// The audio and the timeline end together (Flite's diphone voices cut the final pause short);
/// the phones in the thesis alphabet, then the prosodic tiers and an empty events tier.
LabelTimeline timelineOf(FliteUtterance& u) {
  if (u.segs.empty()) u.segs.push_back({"pau", Seconds(0.0), Seconds(0.0)});
  AudioBuffer& audio = u.audio;
  Seconds labelled = u.segs.back().end;
  int64_t wantSamples = std::llround(labelled.count() * audio.sampleRate);
  if (wantSamples > audio.frameCount()) audio.samples.resize(static_cast<size_t>(wantSamples), 0.0f);
  u.segs.back().end = audio.duration();
  LabelTimeline tl;
  Tier flitePhones = Tier::intervalTier(std::string(tier_names::kPhones));
  for (const auto& s : u.segs)
    if (s.end > s.begin) flitePhones.intervals.push_back({{s.begin, s.end}, s.name});
  tl.extent = {Seconds(0.0), audio.duration()};
  tl.tiers = {toThesisPhones(flitePhones, PhoneSet::Flite).tier, u.syllables, u.words, u.stress, u.tones, u.breaks,
              Tier::pointTier(std::string(tts_tiers::kEvents))};
  return tl;
}

/// Inserts the pause of timed[i] into the audio and the timeline at its time; the markers
/// after it move with the time inserted.
void insertPause(const PauseMarker& pause, size_t i, std::vector<TimedMarker>& timed, LabelTimeline& tl,
                 AudioBuffer& audio) {
  Seconds t = timed[i].time;
  int64_t at = std::clamp<int64_t>(std::llround(t.count() * audio.sampleRate), 0, audio.frameCount());
  int64_t n = std::llround(pause.duration.count() * audio.sampleRate);
  audio.samples.insert(audio.samples.begin() + at, static_cast<size_t>(n), 0.0f);
  Seconds d(static_cast<double>(n) / audio.sampleRate);
  const Seconds eps(0.5 / audio.sampleRate);
  shiftFrom(tl, t, d, eps);
  for (size_t j = i + 1; j < timed.size(); ++j) timed[j].time += d;
  // The inserted time is silence in the phone tier.
  Tier& phones = tl.tiers[0];
  auto it = std::find_if(phones.intervals.begin(), phones.intervals.end(),
                         [&](const LabelInterval& iv) { return iv.range.begin >= t - eps; });
  bool merged = false;
  if (it != phones.intervals.begin() && std::prev(it)->text == "sil" && std::prev(it)->range.end >= t - eps) {
    std::prev(it)->range.end = std::max(std::prev(it)->range.end, t + d);  // a pause already there grows
    merged = true;
    if (it != phones.intervals.end() && it->text == "sil") {  // and meets the one after it
      std::prev(it)->range.end = it->range.end;
      phones.intervals.erase(it);
    }
  }
  if (!merged) {
    if (it != phones.intervals.begin() && std::prev(it)->range.end > t + eps) std::prev(it)->range.end = t;
    if (it != phones.intervals.end() && it->text == "sil")
      it->range.begin = t;
    else
      phones.intervals.insert(it, {{t, t + d}, "sil"});
  }
}

/// Markers: each at the start of the token after it; pauses inserted (latest first, so earlier
/// times stay put); all in the events tier.
std::vector<TimedMarker> placeMarkers(const MarkedText& marked, const FliteUtterance& u, LabelTimeline& tl,
                                      AudioBuffer& audio) {
  auto timeOfToken = [&](size_t k) {
    if (k < u.tokenStarts.size()) return u.tokenStarts[k];
    return u.speechEnd;
  };
  std::vector<TimedMarker> timed;
  for (const auto& m : marked.markers) timed.push_back({timeOfToken(m.tokensBefore), m});
  for (size_t i = timed.size(); i-- > 0;)
    if (const auto* pause = std::get_if<PauseMarker>(&timed[i].marker.what)) insertPause(*pause, i, timed, tl, audio);
  for (auto& m : timed) tl.tiers.back().points.push_back({m.time, m.marker.source});
  std::stable_sort(tl.tiers.back().points.begin(), tl.tiers.back().points.end(),
                   [](const LabelPoint& a, const LabelPoint& b) { return a.time < b.time; });
  return timed;
}

}  // namespace

TtsResult synthesize(std::string_view text, const TtsOptions& options) {
  MarkedText marked = parseMarkup(text);
  bool hasPause = std::any_of(marked.markers.begin(), marked.markers.end(),
                              [](const Marker& m) { return std::holds_alternative<PauseMarker>(m.what); });
  if (tokenizeWords(marked.text).empty() && !hasPause) throw DataError("nothing to say: the text has no words");
  FliteUtterance u = runFlite(marked.text, options.voice);
  TtsResult result;
  result.timeline = timelineOf(u);
  result.audio = std::move(u.audio);
  result.markers = placeMarkers(marked, u, result.timeline, result.audio);
  LabelTimeline& tl = result.timeline;
  tl.extent = {Seconds(0.0), result.audio.duration()};
  if (!tl.tiers[0].intervals.empty()) tl.tiers[0].intervals.back().range.end = result.audio.duration();
  if (auto p = tl.problem()) throw DataError("internal: synthesized timeline is inconsistent: " + *p);
  return result;
}

}  // namespace thead::core
