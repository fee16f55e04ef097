#pragma once
// Text-to-speech with Flite (its C API, not the flite program): the audio, and the timeline of
// what was said, in the thesis alphabet (diphthongs split), with syllables, lexical stress and
// the prosodic events Flite predicts (ToBI pitch accents and boundary tones, phrase breaks).
// Text may carry markup (Markup.h): pauses are inserted as silence, expression markers become
// timed events. Words not in Flite's lexicon get its letter-to-sound rules; numbers and
// abbreviations are expanded by its text front end.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/speech/Markup.h"

namespace thead::core {

enum class TtsVoice { Kal16, Slt, Rms, Awb };

std::string_view ttsVoiceName(TtsVoice voice);
std::optional<TtsVoice> ttsVoiceFromName(std::string_view name);  ///< "kal16", "slt", "rms", "awb"

/// Tier names of a synthesized timeline.
namespace tts_tiers {
inline constexpr std::string_view kStress = "stress";  ///< per syllable: "1" stressed, "0" not
inline constexpr std::string_view kTones =
    "tones";  ///< points: pitch accents (H*, L+H*, ...) and boundary tones (L-L%, ...)
inline constexpr std::string_view kBreaks =
    "breaks";  ///< points at phrase ends: ToBI break index "3" (minor) or "4" (major)
inline constexpr std::string_view kEvents = "events";  ///< points: the markup markers as written
}  // namespace tts_tiers

struct TtsOptions {
  TtsVoice voice = TtsVoice::Kal16;
  bool isValid(std::string* why = nullptr) const;
};

struct TimedMarker {
  Seconds time{0.0};  ///< where it takes effect: a pause's start, an expression's onset
  Marker marker;
};

struct TtsResult {
  AudioBuffer audio;       ///< mono, at the voice's rate (16 kHz)
  LabelTimeline timeline;  ///< phones, syllables, words, stress, tones, breaks, events
  std::vector<TimedMarker> markers;
};

/// Synthesizes text. The last phone ends exactly where the audio ends. Throws DataError for
/// malformed markup (quoting it) or a text with nothing to say.
TtsResult synthesize(std::string_view text, const TtsOptions& options = {});

}  // namespace thead::core
