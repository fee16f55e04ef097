// thead tts TEXT|--text-file F -o OUT.wav [--voice V] [--phonemes OUT.phn] [--textgrid OUT.TextGrid]
#include <chrono>
#include <cstdio>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/speech/Tts.h"

namespace thead::app {
namespace {

struct TtsArgs {
  std::string text, textFile, out, voice = "kal16", phonemes, textgrid;
};

int runTts(const TtsArgs& a) {
  std::string text = a.text;
  if (!a.textFile.empty()) text = core::readTextFile(a.textFile).utf8;
  if (!a.text.empty() && !a.textFile.empty()) throw core::DataError("give either TEXT or --text-file, not both");
  auto voice = core::ttsVoiceFromName(a.voice);
  if (!voice) throw core::DataError("unknown voice \"" + a.voice + "\" (kal16, slt, rms, awb)");
  core::TtsOptions o;
  o.voice = *voice;
  auto t0 = std::chrono::steady_clock::now();
  core::TtsResult r = core::synthesize(text, o);
  double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Write every output only after synthesis succeeded: a failure leaves no partial files.
  core::writeWav(a.out, r.audio);
  if (!a.phonemes.empty()) {
    core::LabelWriteOptions w;
    w.format = core::LabelFormat::Thesis;
    core::writeLabels(r.timeline, a.phonemes, w);
  }
  if (!a.textgrid.empty()) {
    core::LabelWriteOptions w;
    w.format = core::LabelFormat::TextGridLong;
    core::writeLabels(r.timeline, a.textgrid, w);
  }
  const core::Tier* phones = r.timeline.phones();
  const core::Tier* words = r.timeline.words();
  std::printf(
      "%s: %.2f s of speech (%s), %zu phones, %zu words, %zu markers; synthesized in %.3f s (%.3f x real time)\n",
      a.out.c_str(), r.audio.duration().count(), a.voice.c_str(), phones ? phones->intervals.size() : 0,
      words ? words->intervals.size() : 0, r.markers.size(), took, took / std::max(1e-9, r.audio.duration().count()));
  return 0;
}

}  // namespace

void addSpeechCommands(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<TtsArgs>();
  CLI::App* t = app.add_subcommand("tts", "Text to speech (Flite) with the phoneme timeline and prosodic events");
  t->add_option("TEXT", a->text, "text to speak; markup: \\!si=300 (pause, ms), Expr(part, name, ms, percent)");
  t->add_option("--text-file", a->textFile, "read the text from a file");
  t->add_option("-o,--output", a->out, "WAV file to write")->required();
  t->add_option("--voice", a->voice, "kal16 (default), slt, rms or awb");
  t->add_option("--phonemes", a->phonemes, "also write the thesis phoneme file (phones, syllables, words)");
  t->add_option("--textgrid", a->textgrid,
                "also write a Praat TextGrid with every tier (stress, tones, breaks, events)");
  t->callback([a, &run] { run = [a] { return runTts(*a); }; });
}

}  // namespace thead::app
