// thead demo: the main job on the built-in default data: label files in every format, the lexicon
// and visemes, corpus coverage, TTS and alignment, and a talking head made from scratch -- the
// virtual talent records a session, which is labelled, analysed, built into a model, and made to
// say a sentence it never recorded.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/corpus/Coverage.h"
#include "thead/database/BuildModel.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoWriter.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/phonetics/Lexicon.h"
#include "thead/phonetics/VisemeHierarchy.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/Synthesize.h"
#include "thead/plot/Chart.h"
#include "thead/session/Session.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/AlignmentEvaluation.h"
#include "thead/speech/LabelSession.h"
#include "thead/speech/LetterToSound.h"
#include "thead/speech/Tts.h"
#include "thead/talent/RecordTalent.h"

namespace thead::core {
extern const std::string_view kSampleFig215;  // resources/samples/fig2-15.phn
}  // namespace thead::core

namespace thead::app {
namespace {

namespace fs = std::filesystem;

/// 1-3: the phoneme file of Fig. 2.15 in every label format, text to phonemes and visemes, and
/// corpus coverage of the built-in sentences and the word list.
void demoLabelsAndCoverage(const fs::path& outDir, const std::string& wordList) {
  // 1. The thesis phoneme file of Fig. 2.15 in every label format.
  fs::path phn = outDir / "fig2-15.phn";
  core::writeTextFile(phn, core::kSampleFig215);
  core::LabelTimeline tl = core::readLabels(phn);
  std::printf("1. %s: %.2f s,", phn.filename().c_str(), tl.extent.duration().count());
  for (const auto& t : tl.tiers) std::printf(" %s (%zu)", t.name.c_str(), t.size());
  std::printf("\n");
  struct Out {
    const char* name;
    core::LabelFormat format;
    core::TextEncoding enc;
  };
  const Out outs[] = {{"fig2-15.TextGrid", core::LabelFormat::TextGridLong, core::TextEncoding::Utf8},
                      {"fig2-15-short.TextGrid", core::LabelFormat::TextGridShort, core::TextEncoding::Utf8},
                      {"fig2-15-utf16.TextGrid", core::LabelFormat::TextGridLong, core::TextEncoding::Utf16BE},
                      {"fig2-15-phones.txt", core::LabelFormat::Audacity, core::TextEncoding::Utf8},
                      {"fig2-15.align", core::LabelFormat::GridAlign, core::TextEncoding::Utf8},
                      {"fig2-15.wrd", core::LabelFormat::TimitWrd, core::TextEncoding::Utf8}};
  for (const auto& o : outs) {
    core::LabelWriteOptions wo;
    wo.format = o.format;
    wo.encoding = o.enc;
    core::writeLabels(tl, outDir / o.name, wo);
    core::LabelTimeline back = core::readLabels(outDir / o.name);
    std::printf("   -> %-24s %-15s read back: %zu tier(s)\n", o.name, std::string(core::formatName(o.format)).c_str(),
                back.tiers.size());
  }

  // 2. Text to phonemes and visemes.
  core::Lexicon lex = core::Lexicon::loadCmudict(core::Lexicon::defaultCmudictPath());
  const auto& visemes = core::VisemeHierarchy::builtin();
  const char* sentence = "The boy enjoyed a good job at the Zürich zoo.";
  core::Transcription t = core::transcribe(lex, sentence);
  std::printf("\n2. \"%s\" (lexicon: %zu words)\n", sentence, lex.wordCount());
  for (size_t i = 0; i < t.words.size(); ++i) {
    std::string ph, vi;
    for (auto p : t.pronunciations[i]) {
      ph += (ph.empty() ? "" : " ") + std::string(core::phonemeName(p));
      vi += (vi.empty() ? "" : " ") + std::string(visemes.className(2, p));
    }
    std::printf("   %-8s %-18s %s\n", t.words[i].c_str(), ph.empty() ? "(not in lexicon)" : ph.c_str(), vi.c_str());
  }

  // 3. Corpus coverage: built-in sentences and the system word list.
  fs::path sentences = outDir / "demo-sentences.txt";
  core::writeTextFile(sentences, core::kDemoSentences);
  std::vector<core::CorpusSpec> corpora{{"demo-sentences", core::CorpusKind::Sentences, sentences}};
  if (fs::exists(wordList))
    corpora.push_back({fs::path(wordList).filename().string(), core::CorpusKind::WordList, wordList});
  else
    std::printf("\n(word list %s not found; install wamerican for the word-list corpus)\n", wordList.c_str());
  core::CoverageReport report;
  {
    ConsoleProgress progress;
    core::CoverageOptions co;
    co.fallback = [](const std::string& w) { return core::lettersToSound(w); };
    report = core::computeCoverage(corpora, lex, visemes, co, progress);
  }
  std::printf("\n3. Tri-viseme coverage (Fig. 2.9)\n%s", report.table().c_str());
  fs::path png = outDir / "coverage.png";
  core::writeCoveragePlot(report, 2, png);
  fs::path levels = outDir / "coverage-by-level.png";
  core::writeCoverageByLevelPlot(report, levels);
  std::printf("   plot of Fig. 2.10 (level 2): %s\n   graph of Fig. 2.9: %s\n", png.string().c_str(),
              levels.string().c_str());
}

/// 4-5: a TTS sentence aligned back and scored, and a viseme preview video of it.
void demoSpeech(const fs::path& outDir) {
  const auto& visemes = core::VisemeHierarchy::builtin();
  // 4. Speech: synthesize a sentence, align the audio back to its text, score the alignment.
  const char* said = "Peter picked a peck of pickled peppers. \\!si=300 Expr(mouth, smile_1, 1300, 60) Bye!";
  core::TtsOptions to;
  to.voice = core::TtsVoice::Slt;
  core::TtsResult tts = core::synthesize(said, to);
  core::writeWav(outDir / "speech.wav", tts.audio);
  core::LabelWriteOptions tg;
  tg.format = core::LabelFormat::TextGridLong;
  core::writeLabels(tts.timeline, outDir / "speech.TextGrid", tg);
  std::printf("\n4. TTS (slt): %.2f s, %zu phones, %zu prosodic events -> speech.wav, speech.TextGrid\n",
              tts.audio.duration().count(), tts.timeline.phones()->intervals.size(),
              tts.timeline.findTier("tones")->points.size());
  std::string plain = core::parseMarkup(said).text;
  if (std::filesystem::exists(core::AlignOptions{}.acousticModel / "mdef")) {
    core::AlignOptions ao;
    ao.speech = core::SpeechKind::Synthetic;  // our TTS voice's boundary model
    core::Aligner aligner(ao);
    core::AlignResult aligned = aligner.align(tts.audio, plain);
    core::writeLabels(aligned.timeline, outDir / "speech-aligned.TextGrid", tg);
    core::AlignmentEvaluation ev = core::evaluateAlignment(*tts.timeline.phones(), core::PhoneSet::Thesis,
                                                           *aligned.timeline.phones(), core::PhoneSet::Thesis);
    std::printf("   aligned back: %.1f%% of %zu boundaries within 20 ms, %d/%d bilabial closures found\n",
                100 * ev.all.within(0.020), ev.all.count(), ev.closures.found, ev.closures.reference);
  } else {
    std::printf("   not aligned back: no PocketSphinx acoustic model in %s (install pocketsphinx-en-us)\n",
                core::AlignOptions{}.acousticModel.string().c_str());
  }

  // 5. A viseme preview video: each frame shows the viseme (level 4) and phone being said.
  core::VideoWriterOptions vo;
  vo.rate = core::FrameRate{{25, 1}};
  vo.preset = "veryfast";
  const int w = 320, h = 240;
  core::VideoWriter video(outDir / "visemes.mp4", w, h, vo, &tts.audio);
  const core::Tier& phones = *tts.timeline.phones();
  int64_t frames = static_cast<int64_t>(std::ceil(tts.audio.duration().count() * 25));
  for (int64_t f = 0; f < frames; ++f) {
    core::Seconds t = vo.rate.timeOf(f) + core::Seconds(0.02);
    const core::LabelInterval* ph = phones.intervalAt(t);
    std::string label = ph ? ph->text : "sil";
    auto p = core::phonemeFromName(label).value_or(core::Phoneme::Sil);
    int cls = visemes.classOf(4, p);
    core::Rgb c = cls < 0 ? core::Rgb{40, 40, 40} : core::paletteColor(static_cast<size_t>(cls));
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(c.b, c.g, c.r));
    std::string vis(visemes.className(4, p));
    cv::putText(img, vis, {20, 120}, cv::FONT_HERSHEY_SIMPLEX, 2.5, cv::Scalar(255, 255, 255), 4, cv::LINE_AA);
    cv::putText(img, label, {20, 200}, cv::FONT_HERSHEY_SIMPLEX, 1.2, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
    video.write(img);
  }
  video.finish();
  std::printf("5. viseme preview: visemes.mp4 (%lld frames at 25 fps, H.264 + AAC)\n", static_cast<long long>(frames));
}

/// 6-10: a talking head from nothing; returns whether it failed (a sentence not recorded, a
/// closure missed).
bool demoTalkingHead(const fs::path& outDir, int talentCount) {
  // 6-9. A talking head from nothing: the virtual talent records a session, which is labelled,
  // analysed and built into a model (one facade), which then says a sentence it never recorded.
  core::HeadModel head = mesh::readHeadModel(mesh::genericHeadModelDir());
  const fs::path sessionDir = outDir / "talent", modelDir = outDir / "talent-model";
  core::TalentModelOptions mo;
  mo.recording.width = 640, mo.recording.height = 480;
  mo.record = core::talentSentences(talentCount, mo.recording.seed);
  mo.record.push_back("Expr(mouth, smile_1, 1500, 100)");  // an expression, recorded as such (§3.4.6)
  core::TalentModelReport tm;
  {
    ConsoleProgress progress;
    tm = core::createTalentModel({sessionDir, modelDir, head, std::nullopt}, mo, progress, printBatchFailure);
  }
  mesh::writeHeadModel(head, modelDir / "head");
  writeTalentSheet(sessionDir, "t001", outDir / "talent-sheet.png", 12, 4);
  if (tm.cancelled || !tm.recording || !tm.labelling || !tm.analysis)
    throw core::DataError("the demo's model was not finished");
  const core::TalentRecordReport& rr = *tm.recording;
  std::printf(
      "\n6. virtual talent: %s\n   %lld frames 640x480 at 30 fps (%s) -> talent/ (video/, audio/, truth/, "
      "session.json), %.0f s\n",
      rr.batch.summary().c_str(), static_cast<long long>(rr.frames), rr.renderer.c_str(), tm.secondsOf("record"));
  std::printf("7. labelled by the aligner: %s, %.0f s\n", tm.labelling->batch.summary().c_str(), tm.secondsOf("label"));
  std::printf("8. analysed (face, features, pose in every frame): %s, %.0f s\n", tm.analysis->batch.summary().c_str(),
              tm.secondsOf("analyse"));
  std::printf("9. model built: %s -> talent-model/, %.0f s\n", tm.build.summary().c_str(), tm.secondsOf("build"));
  for (const auto& n : tm.notes) std::printf("   (%s)\n", n.c_str());

  // 10. A sentence the talent never recorded, through TTS, both renderers.
  const std::string line =
      "Hello! I am a talking head. Expr(mouth, smile_1, 1200, 80) I was made from recordings of a virtual talent in a "
      "few minutes.";
  core::TalkingHead th = openTalkingHead(modelDir);
  bool failed = rr.batch.failed > 0;
  for (auto kind : {core::HeadRendererKind::TwoAndHalfD, core::HeadRendererKind::ThreeD}) {
    core::SynthesisOptions so;
    so.renderer = kind;
    const fs::path video =
        outDir / (kind == core::HeadRendererKind::ThreeD ? "talking-head-3d.mp4" : "talking-head.mp4");
    core::SynthesisReport sr;
    {
      ConsoleProgress progress;
      sr = core::synthesizeVideo(th, core::SpeechInput::fromText(line), so, video, progress);
    }
    std::printf("10. \"%s\" -> %s\n   %s\n", line.c_str(), video.filename().c_str(), sr.summary().c_str());
    failed |= sr.missedClosures > 0;
  }
  return failed;
}

int runDemo(const fs::path& outDir, const std::string& wordList, int talentCount) {
  fs::create_directories(outDir);
  std::printf("Talking-Head Studio demo, writing to %s\n\n", outDir.string().c_str());

  demoLabelsAndCoverage(outDir, wordList);
  demoSpeech(outDir);
  const bool failed = demoTalkingHead(outDir, talentCount);
  std::printf("\nDemo finished.\n");
  return failed ? 1 : 0;
}

}  // namespace

void addDemoCommand(CLI::App& app, CommandRun& run) {
  auto out = std::make_shared<std::string>("thead-demo");
  auto words = std::make_shared<std::string>("/usr/share/dict/american-english");
  CLI::App* d = app.add_subcommand("demo", "Run the main job on the built-in default data");
  d->add_option("-o,--output", *out, "folder for the files it writes (default: thead-demo)");
  d->add_option("--words", *words, "word list for the coverage step (default: wamerican's)");
  auto sentences = std::make_shared<int>(40);
  d->add_option("--sentences", *sentences, "sentences the virtual talent records for its model (default 40)")
      ->check(CLI::Range(4, 2000));
  d->callback(
      [out, words, sentences, &run] { run = [out, words, sentences] { return runDemo(*out, *words, *sentences); }; });
}

}  // namespace thead::app
