// thead speak --connect URL --model M TEXT -o OUT.mp4: the help-desk agent's client (thesis §3.6.2)
// on the command line -- the server sends the animation parameters and the speech, this side holds
// the model and renders them; prints the latency to the first frame and the bandwidth, against the
// same sentence sent as H.264 (--compare).
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoWriter.h"
#include "thead/service/HelpDesk.h"

namespace thead::app {

namespace {

struct SpeakArgs {
  std::string url, model, text, textFile, out, tokenFile, voice = "kal16";
  uint64_t seed = 1;
  bool compare = false;
};

int runSpeak(SpeakArgs& a) {
  core::RemoteRequest rq;
  rq.url = a.url;
  rq.voice = a.voice;
  rq.seed = a.seed;
  if (!a.tokenFile.empty()) rq.token = std::string(core::trim(core::readTextFile(a.tokenFile).utf8));
  if (a.text.empty() == a.textFile.empty()) throw core::DataError("say what to say: a TEXT or --text-file F");
  rq.text = a.text.empty() ? core::readTextFile(a.textFile).utf8 : a.text;
  const core::TalkingHead head = openTalkingHead(a.model);

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const core::RemoteAnimation anim = core::fetchRemoteAnimation(rq);
  core::checkAnimationAgainst(anim, head);
  auto renderer = core::makeHeadRenderer(head, core::HeadRendererKind::TwoAndHalfD);
  core::VideoWriterOptions vo;
  vo.rate = core::FrameRate::fromPerSecond(anim.fps);
  vo.preset = "veryfast";
  core::VideoWriter writer(a.out, head.camera().width, head.camera().height, vo, &anim.audio);
  double firstFrame = 0;
  for (size_t i = 0; i < anim.frames.size(); ++i) {
    writer.write(renderer->render(anim.frames[i]));
    if (i == 0) firstFrame = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  writer.finish();
  const double total = std::chrono::duration<double>(Clock::now() - t0).count();
  const double speech = anim.audio.duration().count();
  auto kbits = [&](size_t bytes) { return speech > 0 ? static_cast<double>(bytes) * 8 / 1000 / speech : 0.0; };
  std::printf("reply: %zu bytes in %.3f s for %.2f s of speech: %.1f kbit/s (Opus audio %zu bytes, %.1f kbit/s)\n",
              anim.replyBytes, anim.replySeconds, speech, kbits(anim.replyBytes), anim.audioBytes,
              kbits(anim.audioBytes));
  std::printf("first frame %.3f s after the request; %zu frames rendered here in %.2f s in all\n", firstFrame,
              anim.frames.size(), total);
  if (a.compare) {
    rq.format = "mp4";
    const core::HttpReply video = core::postSynth(rq);
    if (video.status == 200)
      std::printf("the same sentence as H.264 + AAC: %zu bytes, %.1f kbit/s (%.1f times the parameters)\n",
                  video.body.size(), kbits(video.body.size()),
                  static_cast<double>(video.body.size()) / static_cast<double>(anim.replyBytes));
  }
  std::printf("written: %s\n", a.out.c_str());
  return 0;
}

}  // namespace

void addSpeakCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<SpeakArgs>();
  CLI::App* s = app.add_subcommand(
      "speak", "The help-desk agent's client: a thead serve sends the animation parameters, this model renders them");
  s->add_option("--connect", a->url, "the server: http://HOST:PORT (thead serve)")->required();
  s->add_option("--model", a->model, "this side's copy of the model the server serves")->required();
  s->add_option("TEXT", a->text, "what to say");
  s->add_option("--text-file", a->textFile, "the text from a file");
  s->add_option("-o,--output", a->out, "OUT.mp4 rendered here")->required();
  s->add_option("--token-file", a->tokenFile, "the server's bearer token");
  s->add_option("--voice", a->voice, "TTS voice: kal16 (default), slt, rms, awb");
  s->add_option("--seed", a->seed, "head motion, blinks, base frames (default 1)");
  s->add_flag("--compare", a->compare, "also fetch the same sentence as H.264 and compare the bytes");
  s->callback([a, &run] { run = [a] { return runSpeak(*a); }; });
}

}  // namespace thead::app
