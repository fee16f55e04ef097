// TTS speed per voice, as a fraction of real time (goal: <= 0.05 on one core).
#include <chrono>

#include <benchmark/benchmark.h>

#include "thead/speech/Tts.h"

using namespace thead::core;

static void BM_Tts(benchmark::State& state) {
  TtsOptions o;
  o.voice = static_cast<TtsVoice>(state.range(0));
  const char* text =
      "The automated newscaster periodically checks the Internet for news updates. After downloading headlines "
      "and summaries, it builds a web site with a talking head that reads them aloud.";
  double audio = 0, cpu = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    TtsResult r = synthesize(text, o);
    cpu += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    audio += r.audio.duration().count();
  }
  state.counters["real_time_factor"] = cpu / audio;
  state.SetLabel(std::string(ttsVoiceName(o.voice)));
}
BENCHMARK(BM_Tts)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// Alignment speed with a loaded aligner (the model is loaded once per job), as a fraction of
// real time on one core (goal: <= 0.05).
#include "thead/speech/Aligner.h"

/// The sentence both alignment benchmarks align: 5 s of the slt voice.
static constexpr const char* kAlignText =
    "Peter picked a peck of pickled peppers from the garden, and the quick brown fox jumped over it.";
static TtsResult alignSpeech() {
  TtsOptions o;
  o.voice = TtsVoice::Slt;
  return synthesize(kAlignText, o);
}

static void BM_Align(benchmark::State& state) {
  const char* text = kAlignText;
  TtsResult tts = alignSpeech();
  AlignOptions ao;
  ao.speech = SpeechKind::Synthetic;  // TTS audio
  Aligner aligner(ao);
  aligner.align(tts.audio, text);  // the first call adds the phone words to the decoder's dictionary
  double cpu = 0, audio = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(aligner.align(tts.audio, text));
    cpu += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    audio += tts.audio.duration().count();
  }
  state.counters["real_time_factor"] = cpu / audio;
}
BENCHMARK(BM_Align)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The learned boundary refinement alone (cepstra + scoring every candidate of every boundary),
// part of BM_Align, as a fraction of real time.
#include "thead/speech/BoundaryModel.h"

static void BM_BoundaryRefine(benchmark::State& state) {
  const char* text = kAlignText;
  TtsResult tts = alignSpeech();
  AlignOptions ao;
  ao.refineLearned = false;
  Aligner aligner(ao);
  AlignResult r = aligner.align(tts.audio, text);
  AudioBuffer audio = resample(tts.audio, 16000, 1);
  double cpu = 0, seconds = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    Tier phones = r.decoderPhones;
    BoundaryModel::builtin(SpeechKind::Synthetic).refine(phones, boundaryCepstra(audio));
    benchmark::DoNotOptimize(phones);
    cpu += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    seconds += audio.duration().count();
  }
  state.counters["real_time_factor"] = cpu / seconds;
  state.counters["boundaries"] = static_cast<double>(r.decoderPhones.intervals.size() - 1);
}
BENCHMARK(BM_BoundaryRefine)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
