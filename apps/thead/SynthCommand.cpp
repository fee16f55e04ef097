// thead synth --model M (TEXT | --text-file F | --audio A (--transcript T | --phonemes F)) -o OUT:
// the talent speaking a text or a recording, as an MP4 with the sound (or PNG frames).
#include <cstdio>
#include <filesystem>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/player/Synthesize.h"

namespace thead::app {

namespace fs = std::filesystem;

core::TalkingHead openTalkingHead(const fs::path& model) {
  const fs::path headDir = mesh::modelHeadDir(model);
  return core::TalkingHead::open(model, mesh::readHeadModel(headDir));
}

namespace {

struct SynthArgs {
  std::string model, text, textFile, audio, transcript, phonemes, out, script, renderer = "2.5d", backend = "auto",
                                                                               voice;
  core::SynthesisOptions options;
};

int runSynth(SynthArgs& a) {
  auto kind = core::headRendererFromName(a.renderer);
  if (!kind) throw core::DataError("--renderer must be 3d or 2.5d");
  a.options.renderer = *kind;
  if (a.backend == "cpu")
    a.options.backend = core::RendererKind::Cpu;
  else if (a.backend == "opengl")
    a.options.backend = core::RendererKind::OpenGl;
  else if (a.backend != "auto")
    throw core::DataError("--backend must be auto, cpu or opengl");
  if (!a.voice.empty()) {
    auto v = core::ttsVoiceFromName(a.voice);
    if (!v) throw core::DataError("unknown voice \"" + a.voice + "\" (kal16, slt, rms, awb)");
    a.options.tts.voice = *v;
  }
  core::SpeechInput in;
  const int given = !a.text.empty() + !a.textFile.empty() + !a.audio.empty();
  if (given != 1)
    throw core::DataError(
        "say what to synthesize: a TEXT, --text-file F, or --audio A with --transcript T or --phonemes F");
  if (!a.text.empty()) in.text = a.text;
  if (!a.textFile.empty()) in.text = core::readTextFile(a.textFile).utf8;
  if (!a.audio.empty()) {
    in.audio = a.audio;
    if (!a.transcript.empty())
      in.transcript = fs::is_regular_file(a.transcript) ? core::readTextFile(a.transcript).utf8 : a.transcript;
    if (!a.phonemes.empty()) in.labels = core::readLabels(a.phonemes);
  }
  std::string why;
  if (!in.isValid(&why) || !a.options.isValid(&why)) throw core::DataError(why);

  auto t0 = std::chrono::steady_clock::now();
  core::TalkingHead head = openTalkingHead(a.model);
  const double openSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("model %s: %zu frames, %dx%d, opened in %.2f s\n", a.model.c_str(), head.frames().size(),
              head.camera().width, head.camera().height, openSeconds);
  core::AnimationPlan plan;
  core::SynthesisReport r;
  {
    ConsoleProgress progress;
    r = core::synthesizeVideo(head, in, a.options, a.out, progress, &plan);
  }
  std::printf("%s\n", r.summary().c_str());
  if (!a.script.empty()) {
    core::writeAnimationScript(plan, head, a.script);  // the plan the video was rendered from
    std::printf("animation script: %s\n", a.script.c_str());
  }
  int nods = 0;
  for (const auto& e : r.motionEvents)
    if (e.what != "none") ++nods;
  if (a.options.renderer == core::HeadRendererKind::ThreeD)
    std::printf("head motion: %d events (accents and reactive nods)\n", nods);
  std::printf("written: %s\n", a.out.c_str());
  return r.cancelled ? 1 : 0;
}

}  // namespace

void addSynthCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* s = app.add_subcommand(
      "synth", "Synthesize a video of the talent speaking a text or a recording (MP4 with sound, or PNG frames)");
  s->add_option("--model", a->model, "talent model folder (thead build-db)")->required();
  s->add_option("TEXT", a->text, "text to say (through TTS; markup \\!si=MS, Expr(...) allowed)");
  s->add_option("--text-file", a->textFile, "the text from a file");
  s->add_option("--audio", a->audio, "recorded speech to animate instead (any audio or video file)");
  s->add_option("--transcript", a->transcript, "with --audio: its words (text, or a text file); aligned here");
  s->add_option("--phonemes", a->phonemes, "with --audio: its phoneme labels (any label format) instead of aligning");
  s->add_option("-o,--output", a->out, "OUT.mp4 (H.264 + AAC), or a folder for PNG frames and speech.wav")->required();
  s->add_option("--renderer", a->renderer,
                "2.5d (recorded base frames, default) or 3d (the head model, synthetic head motion)");
  s->add_option("--backend", a->backend, "3D renderer: auto (OpenGL when available), cpu or opengl");
  s->add_option("--seed", a->options.seed, "head motion, blinks and base frames (3D: the texture frame) (default 1)");
  s->add_option("--fps", a->options.fps, "output frame rate (default 30)");
  s->add_option("--voice", a->voice, "TTS voice: kal16 (default), slt, rms, awb");
  s->add_option("--script", a->script,
                "also write the animation script (JSON: samples, lids, base frame, head per frame)");
  s->add_option("--motions", a->options.motionLibrary,
                "head motion library (JSON; default MODEL/motions.json, else built-in)");
  s->add_option("--exclude-sentence", a->options.excludeSentence,
                "leave this recorded sentence out of the search and the base frames (to compare with it)");
  s->add_option("--crf", a->options.video.crf, "H.264 quality (default 18)");
  addSelectionOptions(s, a->options.selection, &a->options.transitions);
  s->callback([a, &run] { run = [a] { return runSynth(*a); }; });
}

}  // namespace thead::app
