#pragma once
// `thead synth`: text (through TTS) or recorded audio becomes a video of the talent speaking it
// (thesis ch. 3): speech and its phoneme timeline, unit selection of the mouth (§3.3), the
// animation script with its transitions (§3.3.9), head motion from the prosody (§3.4.2-3.4.5),
// blinks (Fig. 3.20), rendering (TalkingHead.h) and muxing with the sound.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoWriter.h"
#include "thead/player/EyeMotion.h"
#include "thead/player/TalkingHead.h"
#include "thead/player/VisualProsody.h"
#include "thead/speech/Tts.h"
#include "thead/synthesis/AnimationScript.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

/// What to say: a text (through TTS, markup allowed), or a recording with its transcript
/// (aligned here) or with its phoneme labels.
struct SpeechInput {
  std::string text;
  std::filesystem::path audio;
  std::string transcript;               ///< with audio: the words said
  std::optional<LabelTimeline> labels;  ///< with audio: its phoneme labels (instead of a transcript)
  static SpeechInput fromText(std::string text);
  static SpeechInput fromRecording(std::filesystem::path audio, std::string transcript);
  bool isValid(std::string* why = nullptr) const;
};

struct SynthesisOptions {
  HeadRendererKind renderer = HeadRendererKind::TwoAndHalfD;
  RendererKind backend = RendererKind::Auto;  ///< of the 3D renderer
  double fps = 30;                            ///< output frame rate
  uint64_t seed = 1;                          ///< head motion, blinks, base frames: same seed, same video
  SelectionOptions selection;                 ///< unit selection (UnitSelection.h defaults)
  TransitionOptions transitions;              ///< blends at junctions (its outputFps is set from fps)
  VisualProsodyOptions prosody;               ///< head motion (3D renderer)
  BlinkOptions blinks;
  GazeOptions gaze;  ///< eye globes (3D renderer)
  /// Head motion library: empty = MODEL/motions.json when the model has one, else the built-in.
  std::filesystem::path motionLibrary;
  /// Leave this recorded sentence out of the search and of the base frames (to compare a synthesis
  /// with its recording).
  std::string excludeSentence;
  TtsOptions tts;
  VideoWriterOptions video;  ///< MP4 output (its rate is set from fps)
  bool isValid(std::string* why = nullptr) const;
};

/// Everything decided before the first picture.
struct AnimationPlan {
  double fps = 30;
  AudioBuffer audio;
  LabelTimeline timeline;  ///< phones, words (and the TTS tiers)
  std::vector<Seconds> accents, jawOpenings;
  SelectionResult selection;  ///< at the recorded rate
  /// Whether the mouth followed the recording's sound (SelectionOptions::acousticNeighbours:
  /// recorded audio and a model that stores its frames' sound; never for TTS).
  bool acousticTarget = false;
  std::vector<ScriptFrame> script;  ///< at fps
  HeadMotionPlan motion;
  std::vector<EyeFrame> blinks;
  std::vector<glm::dvec2> gaze;                                     ///< eye-globe turn per frame (degrees)
  std::vector<PlayerFrame> frames;                                  ///< at fps: what each output frame shows
  std::string motionLibrary;                                        ///< which library the head motion came from
  double speechSeconds = 0, selectionSeconds = 0, planSeconds = 0;  ///< where the time went
  /// Frames of the output whose target phoneme is m, b or p (per closure: its frame range).
  std::vector<std::pair<int, int>> closures;
  /// Output frames of each expression played (first, last).
  std::vector<std::pair<int, int>> expressionWindows;
  bool cancelled = false;  ///< the ProgressSink asked to stop: the plan is incomplete
};

/// Speech, selection, script, motion and the per-frame plan. Throws DataError for invalid
/// input or options (naming what to fix). progress, if given, hears the stages and may cancel
/// between them: the plan comes back with cancelled set and no frames.
AnimationPlan planAnimation(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options,
                            ProgressSink* progress = nullptr);

struct SynthesisReport {
  int64_t frames = 0;
  double fps = 30;
  Seconds duration{0.0};  ///< of the audio
  std::string renderer;
  double speechSeconds = 0, selectionSeconds = 0, planSeconds = 0, renderSeconds = 0, encodeSeconds = 0,
         totalSeconds = 0;
  double firstFrameSeconds = 0;  ///< from the request to the first picture (the dialog latency of §3.5.2)
  int segments = 0;
  double meanSegmentFrames = 0;
  int closureWindows = 0, missedClosures = 0;
  int accents = 0;
  bool acousticTarget = false;  ///< AnimationPlan::acousticTarget
  std::vector<HeadMotionPlan::Event> motionEvents;
  bool cancelled = false;
  std::string summary() const;
};

/// Synthesizes and writes the video: out ending in .mp4 = H.264 + AAC; otherwise a folder of
/// PNG frames (frame00000.png ...) with the sound beside them (speech.wav). Throws DataError /
/// IoError; cancelling leaves no partial MP4. planOut, if given, receives the plan rendered.
SynthesisReport synthesizeVideo(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options,
                                const std::filesystem::path& out, ProgressSink& progress,
                                AnimationPlan* planOut = nullptr);

/// Writes what each frame of a plan shows as JSON ("thead-animation-script", version 2): per
/// output frame the mouth sample (and the one blended in, with its weight), the eyes, the lids,
/// the base frame (each as SENTENCE:FRAME), the head's angles and shoulder shift; and the head
/// motion events. The script of `thead synth --script` and of the preview's export. Throws IoError.
void writeAnimationScript(const AnimationPlan& plan, const TalkingHead& head, const std::filesystem::path& file);

/// Pitch accents of a TTS timeline carried over to an aligned recording of the same words:
/// each accent keeps its word and its place in the word. Empty when the words differ.
std::vector<Seconds> transferAccents(const LabelTimeline& tts, const LabelTimeline& recorded);

}  // namespace thead::core
