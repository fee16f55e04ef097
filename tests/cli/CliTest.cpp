// The thead command line as a user meets it: help for every command, exit status, one-line
// errors that name the file, and conversions of real files that Praat then reads.
#include <algorithm>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "TestSupport.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoReader.h"

using thead::test::runCommand;
using thead::test::TempDir;

namespace {
std::string cli(const std::string& args) { return std::string("'") + THEAD_CLI + "' " + args; }
std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }
size_t lineCount(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }
/// A command that must fail (non-zero status) saying `what`.
void expectFailure(const std::string& args, const std::string& what) {
  auto r = runCommand(cli(args));
  EXPECT_NE(r.status, 0) << args;
  EXPECT_NE(r.output.find(what), std::string::npos) << args << ": " << r.output;
}
}  // namespace

TEST(Cli, EveryCommandHasHelp) {
  for (const char* cmd :
       {"convert",       "coverage",     "phonemes",       "visemes",        "transcribe",       "demo",
        "probe",         "frame",        "session import", "session status", "session label",    "session plosives",
        "tts",           "align",        "align-eval",     "align-train",    "model generate",   "model check",
        "talent record", "talent sheet", "pose-study",     "analyze",        "analyze-train",    "build-db",
        "db stats",      "db features",  "db discard",     "db restore",     "db move-boundary", "db history",
        "db check",      "db upgrade",   "db undo",        "db redo",        "db sample",        "db sheet",
        "db visemes",    "db motions",   "db grain",       "db masks",       "select",           "evaluate",
        "synth",         "closures"}) {
    auto r = runCommand(cli(std::string(cmd) + " --help"));
    EXPECT_EQ(r.status, 0) << cmd;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << cmd;
  }
  EXPECT_NE(runCommand(cli("")).status, 0);
  EXPECT_NE(runCommand(cli("nosuchcommand")).status, 0);
}

TEST(Cli, ConvertThesisToTextGridAndBack) {
  TempDir dir;
  auto src = thead::test::sourceDir() / "resources/samples/fig2-15.phn";
  auto r = runCommand(cli("convert " + q(src) + " " + q(dir / "a.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(cli("convert " + q(dir / "a.TextGrid") + " " + q(dir / "b.phn")));
  ASSERT_EQ(r.status, 0) << r.output;
  std::string original = thead::core::readTextFile(src).utf8;
  std::string back = thead::core::readTextFile(dir / "b.phn").utf8;
  // Same lines but the separator's name (the output's stem).
  EXPECT_EQ(back.substr(back.find('\n')), original.substr(original.find('\n')));
}

TEST(Cli, MalformedInputGivesOneLineNamingFileAndLine) {
  TempDir dir;
  thead::test::writeBytes(dir / "bad.phn", "1.0 : SIL : sil : <SIL>\n0.5 : d : :\n");
  auto r = runCommand(cli("convert " + q(dir / "bad.phn") + " " + q(dir / "out.TextGrid")));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lineCount(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find("bad.phn:2:"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.TextGrid"));

  r = runCommand(cli("convert " + q(dir / "missing.phn") + " " + q(dir / "o.TextGrid")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing.phn"), std::string::npos);
  r = runCommand(
      cli("convert " + q(thead::test::sourceDir() / "resources/samples/fig2-15.phn") + " " + q(dir / "o.xyz")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--to"), std::string::npos) << r.output;
  r = runCommand(cli("convert a b --to nosuchformat"));
  EXPECT_EQ(r.status, 1);
}

TEST(Cli, TimitPhonesAndWordsToOneTextGridThatPraatReads) {
  THEAD_REQUIRE_SHARED_DATA(dir0, "timit-sample/dr1-fvmh0");
  TempDir dir;
  auto r = runCommand(cli("convert " + q(dir0 / "sa2.phn") + " --from timit-phn --with " + q(dir0 / "sa2.wrd") +
                          " --phones timit " + q(dir / "sa2.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  auto tl = thead::core::readLabels(dir / "sa2.TextGrid");
  ASSERT_NE(tl.phones(), nullptr);
  ASSERT_NE(tl.words(), nullptr);
  EXPECT_EQ(tl.words()->intervals.front().text, "don't");
  for (const auto& iv : tl.phones()->intervals) EXPECT_NE(iv.text.find("cl"), 0u) << "closure left: " << iv.text;
  if (runCommand("command -v praat").status != 0) GTEST_SKIP() << "praat not installed";
  auto p = runCommand("praat --run " + q(thead::test::sourceDir() / "tests/data/print-textgrid.praat") + " " +
                      q(dir / "sa2.TextGrid"));
  ASSERT_EQ(p.status, 0) << p.output;
  EXPECT_NE(p.output.find("tier words interval"), std::string::npos) << p.output;
  // And to the thesis format, with syllables made from phones and words.
  r = runCommand(cli("convert " + q(dir / "sa2.TextGrid") + " " + q(dir / "sa2.phn")));
  ASSERT_EQ(r.status, 0) << r.output;
  auto th = thead::core::readLabels(dir / "sa2.phn");
  ASSERT_NE(th.syllables(), nullptr);
  EXPECT_GE(th.syllables()->intervals.size(), th.words()->intervals.size());
}

TEST(Cli, CoverageTableAndPlot) {
  TempDir dir;
  thead::core::writeTextFile(dir / "s.txt", "The quick brown fox jumps over the lazy dog.\n");
  auto r = runCommand(cli("coverage --sentences fox=" + q(dir / "s.txt") + " --plot " + q(dir / "c.png")));
  if (!std::filesystem::exists("/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"))
    GTEST_SKIP() << "CMUdict not installed";
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("fox"), std::string::npos);
  EXPECT_NE(r.output.find("L4 (n=7)"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "c.png"));
  r = runCommand(cli("coverage --words " + q(dir / "none.txt")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("none.txt"), std::string::npos);
  r = runCommand(cli("coverage"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--words"), std::string::npos);
  r = runCommand(cli("coverage --level 9 --words " + q(dir / "s.txt")));
  EXPECT_EQ(r.status, 1);
}

TEST(Cli, TranscribeReportsUnknownWords) {
  if (!std::filesystem::exists("/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"))
    GTEST_SKIP() << "CMUdict not installed";
  auto r = runCommand(cli("transcribe 'the boy in Z\xC3\xBCrich' --visemes 4 --strict"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("boy\tb ao y\tP O I"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not in the lexicon: Z\xC3\xBCrich"), std::string::npos) << r.output;
}

TEST(Cli, PhonemesAndVisemesListings) {
  auto r = runCommand(cli("phonemes"));
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("36 phonemes"), std::string::npos);
  r = runCommand(cli("visemes --level 4"));
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("level 4: 7 visemes"), std::string::npos);
  TempDir dir;
  thead::test::writeBytes(dir / "v.txt", "level 0 3\nA = p\n");
  r = runCommand(cli("visemes --file " + q(dir / "v.txt")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("v.txt:1"), std::string::npos) << r.output;
}

TEST(Cli, ProbeAndFrameOfARealClip) {
  THEAD_REQUIRE_SHARED_DATA(clip, "grid/s1/bbaf2n.mpg");
  TempDir dir;
  std::string idx = " --index-dir " + q(dir / "idx");
  auto r = runCommand(cli("probe " + q(clip) + idx));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("mpeg1video 360x288, 25 fps (25.000), 75 frames, 3.000 s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("audio:     mp2, 44100 Hz, 2 channel(s)"), std::string::npos) << r.output;
  r = runCommand(cli("frame " + q(clip) + " 40 -o " + q(dir / "f40.png") + idx));
  ASSERT_EQ(r.status, 0) << r.output;
  cv::Mat png = cv::imread((dir / "f40.png").string());
  thead::core::VideoReaderOptions o;
  o.indexDir = dir / "idx";
  EXPECT_EQ(cv::norm(png, thead::core::VideoReader::open(clip, o)->frame(40), cv::NORM_INF), 0.0);
  r = runCommand(cli("frame " + q(clip) + " 100 -o " + q(dir / "x.png") + idx));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lineCount(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find("frame 100 is out of range: the video has 75 frames"), std::string::npos) << r.output;
  r = runCommand(cli("probe " + q(dir / "none.mpg")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("none.mpg: file not found"), std::string::npos) << r.output;
}

TEST(Cli, GridImportSurvivesAKillAndResumes) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  TempDir dir;
  auto session = dir / "s1";
  // Start an import, kill it hard after a moment, then run it again.
  // Kill it once a few sentences are done (at most 20 s of waiting, however loaded the machine).
  auto manifest = q(session / "session.json");
  auto r =
      runCommand("(" + cli("session import " + q(grid) + " -o " + q(session) + " --layout grid --jobs 1 --copy") +
                 " >/dev/null 2>&1 & pid=$!; for i in $(seq 200); do n=$(grep -c '\"done\"' " + manifest +
                 " 2>/dev/null); [ \"${n:-0}\" -ge 5 ] && break; sleep 0.1; done; kill -9 $pid; wait $pid) ; true");
  auto status = runCommand(cli("session status " + q(session)));
  ASSERT_EQ(status.status, 0) << status.output;  // the manifest survived the kill
  r = runCommand(cli("session import " + q(grid) + " -o " + q(session) + " --layout grid --copy"));
  ASSERT_EQ(r.status, 0) << r.output;
  int done = -1, skipped = -1;
  ASSERT_EQ(std::sscanf(r.output.c_str(), "import: %d done, %d skipped", &done, &skipped), 2) << r.output;
  EXPECT_GT(skipped, 0) << "the killed run kept nothing";
  EXPECT_GT(done, 0) << "the first run was not interrupted";
  EXPECT_EQ(done + skipped, 400);
  status = runCommand(cli("session status " + q(session)));
  EXPECT_NE(status.output.find("400 sentence(s), 29998 frames"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("import       400 done     0 failed     0 pending"), std::string::npos) << status.output;
  r = runCommand(cli("session status " + q(dir / "nosession")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("not a session folder"), std::string::npos);
}

TEST(Cli, TtsWritesAudioPhonemesAndTextGridThatAgree) {
  TempDir dir;
  auto r = runCommand(cli("tts 'The Duke did a good job, \\!si=250 I think.' -o " + q(dir / "a.wav") + " --phonemes " +
                          q(dir / "a.phn") + " --textgrid " + q(dir / "a.TextGrid") + " --voice slt"));
  ASSERT_EQ(r.status, 0) << r.output;
  auto phn = thead::core::readLabels(dir / "a.phn");
  auto tg = thead::core::readLabels(dir / "a.TextGrid");
  ASSERT_NE(tg.findTier("tones"), nullptr);
  ASSERT_NE(tg.findTier("events"), nullptr);
  EXPECT_EQ(tg.findTier("events")->points.at(0).text, "\\!si=250");
  // The thesis file keeps 6 decimals; the WAV has whole samples.
  EXPECT_NEAR(phn.extent.end.count(), tg.extent.end.count(), 1e-6);
  if (runCommand("command -v ffprobe").status == 0) {
    auto d = runCommand("ffprobe -v error -show_entries format=duration -of csv=p=0 " + q(dir / "a.wav"));
    EXPECT_NEAR(std::stod(d.output), tg.extent.end.count(), 1.0 / 16000 + 1e-6);
  }
  if (runCommand("command -v praat").status == 0) {
    auto p = runCommand("praat --run " + q(thead::test::sourceDir() / "tests/data/print-textgrid.praat") + " " +
                        q(dir / "a.TextGrid"));
    EXPECT_EQ(p.status, 0) << p.output;
    EXPECT_NE(p.output.find("tier tones point"), std::string::npos) << p.output;
  }
}

TEST(Cli, TtsFailuresLeaveNoFiles) {
  TempDir dir;
  auto r = runCommand(cli("tts 'Hello \\!si=abc there' -o " + q(dir / "b.wav") + " --phonemes " + q(dir / "b.phn")));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lineCount(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find("malformed marker \"\\!si=abc\""), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.wav"));
  EXPECT_FALSE(std::filesystem::exists(dir / "b.phn"));
  r = runCommand(cli("tts hello --voice robot -o " + q(dir / "c.wav")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("kal16, slt, rms, awb"), std::string::npos);
  r = runCommand(cli("tts '...' -o " + q(dir / "d.wav")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nothing to say"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "d.wav"));
}

TEST(Cli, AlignAndEvaluate) {
  if (!std::filesystem::exists("/usr/share/pocketsphinx/model/en-us/en-us/mdef"))
    GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  TempDir dir;
  const std::string text = "Five wise men wove thick woollen vests for the winter.";
  auto r = runCommand(
      cli("tts '" + text + "' --voice awb -o " + q(dir / "a.wav") + " --textgrid " + q(dir / "ref.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  thead::core::writeTextFile(dir / "a.txt", text + "\n");
  r = runCommand(cli("align " + q(dir / "a.wav") + " " + q(dir / "a.txt") + " -o " + q(dir / "a.phn") + " --textgrid " +
                     q(dir / "a.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  auto phn = thead::core::readLabels(dir / "a.phn");
  ASSERT_NE(phn.words(), nullptr);
  EXPECT_EQ(phn.words()->intervals.size(), 10u);
  r = runCommand(cli("align-eval " + q(dir / "ref.TextGrid") + " " + q(dir / "a.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("<=20ms"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bilabial closures"), std::string::npos) << r.output;
  // Failures: no words, silent audio, audio far too short; no output file left behind.
  r = runCommand(cli("align " + q(dir / "a.wav") + " ' ... ' -o " + q(dir / "x.phn")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no words"), std::string::npos) << r.output;
  r = runCommand("ffmpeg -v error -y -f lavfi -t 0.3 -i anullsrc=r=16000:cl=mono " + q(dir / "silent.wav"));
  if (r.status == 0) {
    r = runCommand(cli("align " + q(dir / "silent.wav") + " 'hello' -o " + q(dir / "y.phn")));
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.output.find("silent"), std::string::npos) << r.output;
  }
  r = runCommand(cli("align " + q(dir / "a.wav") + " '" + text + " " + text + " " + text + " " + text + " " + text +
                     "' -o " + q(dir / "z.phn")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("too short"), std::string::npos) << r.output;
  for (const char* f : {"x.phn", "y.phn", "z.phn"}) EXPECT_FALSE(std::filesystem::exists(dir / f)) << f;
}

TEST(Cli, AlignTrainWritesAModelThatAlignLoads) {
  if (!std::filesystem::exists("/usr/share/pocketsphinx/model/en-us/en-us/mdef"))
    GTEST_SKIP() << "pocketsphinx-en-us is not installed";
  TempDir dir;
  thead::core::writeTextFile(dir / "s.txt", "Bring the heavy box to the shed.\nWarm bread is a simple pleasure.\n");
  // Two hand-labelled recordings in folders of their own (two "speakers"): TTS audio with its
  // timeline as the "hand" labels; and one folder entry without labels, which is left out with
  // a reason.
  std::filesystem::create_directories(dir / "ref/p1");
  std::filesystem::create_directories(dir / "ref/p2");
  auto r = runCommand(cli("tts 'Many boats were moored along the pier.' --voice rms -o " + q(dir / "ref/p1/a.wav") +
                          " --textgrid " + q(dir / "ref/p1/a.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  thead::core::writeTextFile(dir / "ref/p1/a.txt", "Many boats were moored along the pier.\n");
  r = runCommand(cli("tts 'A lamb lay by the barn.' --voice awb -o " + q(dir / "ref/p2/c.wav") + " --textgrid " +
                     q(dir / "ref/p2/c.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  thead::core::writeTextFile(dir / "ref/p2/c.txt", "A lamb lay by the barn.\n");
  r = runCommand(cli("tts 'No labels here.' -o " + q(dir / "ref/b.wav")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = runCommand(cli("align-train --sentences " + q(dir / "s.txt") + " --voices slt --reference " + q(dir / "ref") +
                     " --hidden 4 --epochs 3 --cross-validate -o " + q(dir / "m.txt")));
  ASSERT_EQ(r.status, 0) << r.output;
  // Each recording also warped by the four default factors.
  EXPECT_NE(r.output.find("corpus: 2 TTS sentences, 2 recordings and 8 warped copies (1 left out)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("no .phn or .TextGrid labels"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("within 20 ms"), std::string::npos) << r.output;
  // The cross-validation's table: a row per left-out folder and the pooled one.
  EXPECT_NE(r.output.find("cross-validation"), std::string::npos) << r.output;
  for (const char* row : {"  p1 ", "  p2 ", "  all "})
    EXPECT_NE(r.output.find(row), std::string::npos) << row << r.output;
  ASSERT_TRUE(std::filesystem::exists(dir / "m.txt"));
  r = runCommand(cli("align " + q(dir / "ref/p1/a.wav") + " " + q(dir / "ref/p1/a.txt") + " --boundary-model " +
                     q(dir / "m.txt") + " -o " + q(dir / "a.phn")));
  EXPECT_EQ(r.status, 0) << r.output;
  // TTS audio with the synthetic-speech model; an unknown kind of speech is refused.
  r = runCommand(cli("align " + q(dir / "ref/p1/a.wav") + " " + q(dir / "ref/p1/a.txt") + " --speech synthetic -o " +
                     q(dir / "s.phn")));
  EXPECT_EQ(r.status, 0) << r.output;
  expectFailure(
      "align " + q(dir / "ref/p1/a.wav") + " " + q(dir / "ref/p1/a.txt") + " --speech robot -o " + q(dir / "r.phn"),
      "robot");
  // Without warps; cross-validation needs two folders of recordings.
  r = runCommand(cli("align-train --voices '' --reference " + q(dir / "ref/p1") +
                     " --no-reference-warps --hidden 4 --epochs 3 -o " + q(dir / "m4.txt")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("1 recordings and 0 warped copies"), std::string::npos) << r.output;
  expectFailure(
      "align-train --voices '' --reference " + q(dir / "ref/p1") + " --cross-validate -o " + q(dir / "m5.txt"),
      "at least two folders");
  expectFailure(
      "align-train --voices '' --reference " + q(dir / "ref/p1") + " --reference-warps 2 -o " + q(dir / "m6.txt"),
      "[0.8, 1.25]");
  // Bad input: a missing folder, an unknown voice, a broken model file; nothing written.
  expectFailure("align-train --voices slt --sentences " + q(dir / "s.txt") + " --reference " + q(dir / "nope") +
                    " -o " + q(dir / "m2.txt"),
                "not a folder");
  expectFailure("align-train --voices robot -o " + q(dir / "m3.txt"), "unknown voice");
  thead::core::writeTextFile(dir / "bad.txt", "version 2\nhidden two\n");
  expectFailure("align " + q(dir / "ref/p1/a.wav") + " " + q(dir / "ref/p1/a.txt") + " --boundary-model " +
                    q(dir / "bad.txt") + " -o " + q(dir / "b.phn"),
                "bad.txt:2");
  for (const char* f : {"m2.txt", "m3.txt", "m5.txt", "m6.txt", "b.phn", "r.phn"})
    EXPECT_FALSE(std::filesystem::exists(dir / f)) << f;
}

TEST(Cli, DemoRunsTheMainJob) {
  TempDir dir;
  // The whole main job, on a smaller session than its default of 40 sentences.
  auto r = runCommand(cli("demo --sentences 12 -o " + q(dir / "demo")));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f :
       {"fig2-15.TextGrid", "coverage.png", "coverage-by-level.png", "speech.wav", "speech.TextGrid", "visemes.mp4",
        "talent/session.json", "talent/truth/t001.csv", "talent/video/t004.mp4", "talent-sheet.png",
        "talent/labels/t012.phn", "talent/analysis/t012.csv", "talent-model/model.json", "talent-model/backdrop.png",
        "talking-head.mp4", "talking-head-3d.mp4"})
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / f)) << f;
  EXPECT_NE(r.output.find("Demo finished."), std::string::npos);
  // Its talking head came through the one session-to-model facade, every stage reported.
  for (const char* stage : {"6. virtual talent: record: 13 done", "7. labelled by the aligner: label: 13 done",
                            "8. analysed", "9. model built: build-db: 13 of 13 sentences"})
    EXPECT_NE(r.output.find(stage), std::string::npos) << stage << "\n" << r.output;
  thead::core::VideoReaderOptions o;
  o.indexDir = dir / "idx";
  auto v = thead::core::VideoReader::open(dir / "demo/visemes.mp4", o);
  EXPECT_TRUE(v->info().hasAudio);
  EXPECT_GT(v->frameCount(), 50);
  // The talking head: as many frames as its sound lasts at 30 fps, with the sound.
  for (const char* name : {"demo/talking-head.mp4", "demo/talking-head-3d.mp4"}) {
    auto th = thead::core::VideoReader::open(dir / name, o);
    EXPECT_TRUE(th->info().hasAudio) << name;
    EXPECT_EQ(th->info().width, 640);
    EXPECT_GT(th->frameCount(), 100) << name;
  }
}

TEST(Cli, RepeatableOptionsTakeOneValueEach) {
  TempDir dir;
  auto src = q(thead::test::sourceDir() / "resources/samples/fig2-15.phn");
  // The output file after --with stays the positional OUT.
  auto r = runCommand(cli("convert " + src + " --with " + src + " " + q(dir / "two.TextGrid")));
  ASSERT_EQ(r.status, 0) << r.output;
  auto tl = thead::core::readLabels(dir / "two.TextGrid");
  EXPECT_EQ(tl.tiers.size(), 6u);
  EXPECT_NE(tl.findTier("phones-2"), nullptr);
  r = runCommand(cli("convert --with " + src + " " + src + " " + q(dir / "first.TextGrid")));  // before them too
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "first.TextGrid"));
  r = runCommand(cli("visemes --level 3 --level 4"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("level 3: 10 visemes"), std::string::npos);
  EXPECT_NE(r.output.find("level 4: 7 visemes"), std::string::npos);
}

TEST(Cli, DbUpgradeRewritesAnOldModelThatOtherCommandsRefuse) {
  TempDir dir;
  const auto m = dir / "old";
  std::filesystem::copy(thead::test::sourceDir() / "tests/data/models/v1-bob", m,
                        std::filesystem::copy_options::recursive);
  expectFailure("db stats " + q(m), "thead db upgrade");
  auto r = runCommand(cli("db upgrade " + q(m)));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("upgraded from version 1 to 3: 21 frames, 63 samples in 3 blocks"), std::string::npos)
      << r.output;
  r = runCommand(cli("db stats " + q(m)));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("21 frames"), std::string::npos) << r.output;
  EXPECT_NE(runCommand(cli("db check " + q(m))).output.find("sound"), std::string::npos);
  r = runCommand(cli("db upgrade " + q(m)));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("already of version 3"), std::string::npos) << r.output;
  expectFailure("db upgrade " + q(dir / "nothing"), "nothing");
}

TEST(Cli, ModelCheckDescribesTheShippedModel) {
  auto r = runCommand(cli("model check"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("valid"), std::string::npos);
  EXPECT_NE(r.output.find("mouth"), std::string::npos);
  TempDir dir;
  ASSERT_EQ(runCommand(cli("model generate -o " + q(dir / "m"))).status, 0);
  auto j = runCommand(cli("model check --json " + q(dir / "m")));
  EXPECT_EQ(j.status, 0);
  EXPECT_NE(j.output.find("\"thead-head-model\""), std::string::npos);
  auto bad = runCommand(cli("model check " + q(dir.path())));
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("model.json"), std::string::npos) << bad.output;
}

TEST(Cli, TalentRecordAndSheet) {
  TempDir dir;
  thead::test::writeBytes(dir / "s.txt", "Bin blue at f two now.\n# a comment\nA map.\n");
  auto r = runCommand(cli("talent record -o " + q(dir / "t") + " --text-file " + q(dir / "s.txt") +
                          " --size 320x240 --fps 25 --seed 3"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("record: 2 done"), std::string::npos) << r.output;
  auto s =
      runCommand(cli("talent sheet " + q(dir / "t") + " -o " + q(dir / "sheet.png") + " --frames 6 --sentence t002"));
  ASSERT_EQ(s.status, 0) << s.output;
  cv::Mat sheet = cv::imread((dir / "sheet.png").string());
  EXPECT_EQ(sheet.cols, 4 * 160);
  EXPECT_EQ(sheet.rows, 2 * 120);
  expectFailure("talent record -o " + q(dir / "u") + " --size 320by240", "WIDTHxHEIGHT");
  EXPECT_FALSE(std::filesystem::exists(dir / "u"));
  // Analysis of the recording, trained from its truth.
  // Without a training file it says what to run, and what it says runs.
  const auto untrained = runCommand(cli("analyze " + q(dir / "t")));
  EXPECT_NE(untrained.status, 0);
  EXPECT_NE(untrained.output.find("thead analyze-train SESSION"), std::string::npos) << untrained.output;
  EXPECT_EQ(untrained.output.find("--from-truth"), std::string::npos) << untrained.output;
  ASSERT_EQ(runCommand(cli("analyze-train " + q(dir / "t"))).status, 0);
  auto an = runCommand(cli("analyze " + q(dir / "t")));
  ASSERT_EQ(an.status, 0) << an.output;
  EXPECT_NE(an.output.find("analyze: 2 done"), std::string::npos) << an.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "t/analysis/t001.csv"));
  // What the training file teaches the analysis, with the shape filter's scans (Fig. 2.18-2.19).
  auto tr = runCommand(cli("analyze " + q(dir / "t") + " --train -o " + q(dir / "train")));
  ASSERT_EQ(tr.status, 0) << tr.output;
  EXPECT_NE(tr.output.find("shape filter (Eq. 2-3)"), std::string::npos) << tr.output;
  EXPECT_NE(tr.output.find("colour boxes"), std::string::npos) << tr.output;
  EXPECT_FALSE(cv::imread((dir / "train/shape-kernel-scan.png").string()).empty());
  EXPECT_FALSE(cv::imread((dir / "train/shape-offset-scan.png").string()).empty());
  // The A/V offset from the plosives ("Bin blue" has two b), reported, then saved for the session.
  auto pl = runCommand(cli("session plosives " + q(dir / "t")));
  ASSERT_EQ(pl.status, 0) << pl.output;
  EXPECT_NE(pl.output.find("plosives measured; offset"), std::string::npos) << pl.output;
  expectFailure("session plosives " + q(dir / "t") + " --set everything", "sentence");
  auto none = runCommand(cli("talent sheet " + q(dir / "t") + " -o " + q(dir / "x.png") + " --sentence nope"));
  EXPECT_NE(none.status, 0);
  EXPECT_NE(none.output.find("nope"), std::string::npos);

  // The model from the analysis, and scrubbing it.
  const std::string m = q(dir / "m");
  auto b = runCommand(cli("build-db " + q(dir / "t") + " -o " + m));
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_NE(b.output.find("2 of 2 sentences"), std::string::npos) << b.output;
  // Parts too small for the encoder: said with the part, its size and what to change (FFmpeg
  // said "Invalid argument"), nothing left behind.
  expectFailure("build-db " + q(dir / "t") + " -o " + q(dir / "small") + " --resolution-scale 0.25",
                "the HEVC encoder takes 16 a side at least (give a larger --resolution-scale");
  EXPECT_FALSE(std::filesystem::exists(dir / "small"));
  EXPECT_FALSE(std::filesystem::exists(dir / "small.building"));
  {
    // Killed (SIGKILL) once it has extracted a sentence, then run again: the extracted sentence
    // is reused, the model the same as the one built in one go.
    const std::string k = q(dir / "killed");
    runCommand("(" + cli("build-db " + q(dir / "t") + " -o " + k + " --jobs 1") +
               " >/dev/null 2>&1 & pid=$!; for i in $(seq 600); do ls " + q(dir / "killed.building") +
               "/.build/*.bin >/dev/null 2>&1 && break; sleep 0.02; done; kill -9 $pid; wait $pid) ; true");
    auto again = runCommand(cli("build-db " + q(dir / "t") + " -o " + k));
    ASSERT_EQ(again.status, 0) << again.output;
    const std::string summary = again.output.substr(again.output.find("build-db:"));
    std::printf("build-db after a kill: %s\n", summary.substr(0, summary.find('\n')).c_str());
    EXPECT_NE(again.output.find("2 of 2 sentences"), std::string::npos) << again.output;
    EXPECT_EQ(again.output.find("0 resumed"), std::string::npos) << "the killed run's extraction was redone";
    auto statsOf = [&](const std::string& model) {
      std::string out = runCommand(cli("db stats " + model)).output;
      return out.substr(out.find('\n'));  // past the first line, which names the folder
    };
    EXPECT_EQ(statsOf(k), statsOf(m)) << "the resumed build differs from the one built in one go";
    // The disk filling up while the model is built again over itself (a child under RLIMIT_FSIZE,
    // SIGXFSZ ignored: writes fail as on a full disk): first while extracting, then while the
    // catalog is written. A clear error, the model as it was, the technician's files kept;
    // with room again the build goes on.
    thead::test::writeBytes(dir / "killed/notes.txt", "checked by J.\n");
    const auto catalogKb = std::filesystem::file_size(dir / "killed/catalog.sqlite") / 1024;
    for (const auto limitKb : {std::uintmax_t{8}, catalogKb - 8}) {
      if (limitKb > 8) {
        // The catalog's turn: both sentences extracted first (a build stopped once their files
        // are there), so that only the catalog is written under the limit.
        runCommand("(" + cli("build-db " + q(dir / "t") + " -o " + k + " --jobs 1 --redo") +
                   " >/dev/null 2>&1 & pid=$!; for i in $(seq 1500); do [ $(ls " + q(dir / "killed.building") +
                   "/.build/*.bin 2>/dev/null | wc -l) -ge 2 ] && break; sleep 0.005; done; kill -STOP $pid; kill -9 "
                   "$pid; wait $pid) 2>/dev/null; true");
      }
      auto full = runCommand("bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(limitKb) + "; " +
                             cli("build-db " + q(dir / "t") + " -o " + k + " --jobs 1") + "\"");
      const size_t error = full.output.rfind("thead: error");
      std::printf("build-db with files limited to %ju kB: %s\n", limitKb,
                  error == std::string::npos ? "no error" : full.output.substr(error).c_str());
      EXPECT_NE(full.status, 0) << full.output;
      EXPECT_NE(full.output.find("is as it was"), std::string::npos) << full.output;
      EXPECT_EQ(statsOf(k), statsOf(m)) << "the model changed";
      EXPECT_NE(runCommand(cli("db check " + k)).output.find("sound"), std::string::npos);
      EXPECT_EQ(thead::test::readBytes(dir / "killed/notes.txt"), "checked by J.\n");
    }
    auto room = runCommand(cli("build-db " + q(dir / "t") + " -o " + k));
    ASSERT_EQ(room.status, 0) << room.output;
    EXPECT_EQ(statsOf(k), statsOf(m));
    EXPECT_EQ(thead::test::readBytes(dir / "killed/notes.txt"), "checked by J.\n") << "carried into the new model";
    EXPECT_FALSE(std::filesystem::exists(dir / "killed.building"));
    EXPECT_FALSE(std::filesystem::exists(dir / "killed.replaced"));
  }
  EXPECT_NE(b.output.find("mouth"), std::string::npos) << b.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "m/head/model.json"));
  // The skin's grain, measured after the build; again, off, and asked badly.
  EXPECT_NE(b.output.find("grain: mouth"), std::string::npos) << b.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "m/grain.json"));
  auto gr = runCommand(cli("db grain " + m + " --session " + q(dir / "t") + " --frames 4"));
  ASSERT_EQ(gr.status, 0) << gr.output;
  EXPECT_NE(gr.output.find("4 frames"), std::string::npos) << gr.output;
  expectFailure("db grain " + m, "--session");
  // The masks: listed with how many samples' lips they cut, exported, a fit tried, bad edits refused.
  auto mk = runCommand(cli("db masks " + m + " --export " + q(dir / "masks")));
  ASSERT_EQ(mk.status, 0) << mk.output;
  EXPECT_NE(mk.output.find("mouth: the mask cuts the lips of"), std::string::npos) << mk.output;
  EXPECT_FALSE(cv::imread((dir / "masks/mouth-mask.png").string(), cv::IMREAD_UNCHANGED).empty());
  EXPECT_EQ(cv::imread((dir / "masks/mouth-mask.png").string(), cv::IMREAD_UNCHANGED).channels(), 1);
  EXPECT_EQ(cv::imread((dir / "masks/mouth-mask.png").string(), cv::IMREAD_UNCHANGED).depth(), CV_16U);
  auto fit = runCommand(cli("db masks " + m + " --fit --dry-run"));
  ASSERT_EQ(fit.status, 0) << fit.output;
  EXPECT_NE(fit.output.find("fitted: mouth"), std::string::npos) << fit.output;
  EXPECT_NE(fit.output.find("smooth curves"), std::string::npos) << fit.output;
  EXPECT_NE(fit.output.find("seam:"), std::string::npos) << fit.output;
  auto eye = runCommand(cli("db masks " + m + " --part eye-left --fit --dry-run"));
  ASSERT_EQ(eye.status, 0) << eye.output;
  EXPECT_NE(eye.output.find("eye-left: the mask cuts the lids of"), std::string::npos) << eye.output;
  cv::imwrite((dir / "small.png").string(), cv::Mat(8, 8, CV_8U, cv::Scalar(255)));
  expectFailure("db masks " + m + " --part mouth --import " + q(dir / "small.png"), "8x8");
  expectFailure("db masks " + m + " --import " + q(dir / "small.png"), "--part");
  thead::test::writeBytes(dir / "bad-masks.json",
                          "{\"format\": \"thead-mask-contours\", \"version\": 1, \"parts\": {\"mouth\": {\"inner\": "
                          "[[0,0],[1,0]], \"outer\": [[0,0],[1,0],[1,1]]}}}");
  expectFailure("db masks " + m + " --contours " + q(dir / "bad-masks.json"), "3 points");
  thead::test::writeBytes(dir / "wavy-masks.json",
                          "{\"format\": \"thead-mask-contours\", \"version\": 2, \"parts\": {\"mouth\": {\"inner\": "
                          "[[0,0],[1,0],[1,1]], \"outer\": [[-1,-1],[2,-1],[2,2],[-1,2]], \"curve\": \"wavy\"}}}");
  expectFailure("db masks " + m + " --contours " + q(dir / "wavy-masks.json"), "polygon or smooth");
  auto hist = runCommand(cli("db history " + m));
  EXPECT_EQ(hist.output.find("mask"), std::string::npos) << "nothing saved: " << hist.output;
  // An exported mask (a TIFF, as a painter would take it) imported back, then undone.
  ASSERT_EQ(runCommand(cli("db masks " + m + " --part mouth --format tif --export " + q(dir / "tif"))).status, 0);
  ASSERT_EQ(
      runCommand(cli("db masks " + m + " --part mouth --format exr --samples 4 --export " + q(dir / "exr"))).status, 0);
  auto sheetInfo = runCommand("oiiotool --info " + q(dir / "exr/mouth-sheet.exr"));
  EXPECT_NE(sheetInfo.output.find("4 channel, half openexr"), std::string::npos) << sheetInfo.output;
  auto tifInfo = runCommand("iinfo " + q(dir / "tif/mouth-mask.tif"));
  EXPECT_NE(tifInfo.output.find("1 channel, uint16 tiff"), std::string::npos) << tifInfo.output;
  auto imp = runCommand(cli("db masks " + m + " --part mouth --import " + q(dir / "tif/mouth-mask.tif")));
  ASSERT_EQ(imp.status, 0) << imp.output;
  EXPECT_NE(imp.output.find("painted"), std::string::npos) << imp.output;
  ASSERT_EQ(runCommand(cli("db undo " + m)).status, 0);
  EXPECT_NE(runCommand(cli("db masks " + m + " --part mouth")).output.find("contours of"), std::string::npos);
  expectFailure("db grain " + q(dir / "nomodel") + " --session " + q(dir / "t"), "nomodel");
  auto grainOff = runCommand(cli("db grain " + m + " --off"));
  ASSERT_EQ(grainOff.status, 0) << grainOff.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "m/grain.json"));
  auto st = runCommand(cli("db stats " + m));
  ASSERT_EQ(st.status, 0) << st.output;
  EXPECT_NE(st.output.find("bits/pixel"), std::string::npos) << st.output;
  // The catalog's integrity: sound, then a copy with pages overwritten is told damaged.
  auto ck = runCommand(cli("db check " + m));
  ASSERT_EQ(ck.status, 0) << ck.output;
  EXPECT_NE(ck.output.find("sound"), std::string::npos) << ck.output;
  std::filesystem::copy(dir / "m", dir / "damaged", std::filesystem::copy_options::recursive);
  {
    std::fstream f(dir / "damaged/catalog.sqlite", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4096);  // pages 2-5: b-tree pages of the tables (the header, page 1, left whole)
    const std::string junk(4 * 4096, '\x55');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  auto bad = runCommand(cli("db check " + q(dir / "damaged")));
  std::printf("db check of a damaged catalog: %s\n", bad.output.c_str());
  EXPECT_NE(bad.status, 0) << bad.output;
  EXPECT_NE(bad.output.find("catalog.sqlite"), std::string::npos) << bad.output;
  EXPECT_NE(st.output.find("feature weights"), std::string::npos) << st.output;
  auto fe = runCommand(cli("db features " + m + " mouth_width_mm --plot " + q(dir / "f.png")));
  ASSERT_EQ(fe.status, 0) << fe.output;
  EXPECT_NE(fe.output.find("sil"), std::string::npos) << fe.output;
  EXPECT_FALSE(cv::imread((dir / "f.png").string()).empty());
  expectFailure("db features " + m + " lip_colour", "pca_1");
  auto discarded = [&] {
    std::string out = runCommand(cli("db stats " + m)).output;
    size_t at = out.find(" discarded)");
    size_t open = out.rfind('(', at);
    return at == std::string::npos ? -1 : std::stoi(out.substr(open + 1, at - open - 1));
  };
  const int before = discarded();  // pose outliers found by build-db
  ASSERT_GE(before, 0);
  auto di = runCommand(cli("db discard " + m + " --sentence t001 --frames 3-7 --reason laugh"));
  ASSERT_EQ(di.status, 0) << di.output;
  EXPECT_NE(di.output.find("5 frames"), std::string::npos) << di.output;
  auto hi = runCommand(cli("db history " + m));
  EXPECT_NE(hi.output.find("discard t001 frames 3-7: laugh"), std::string::npos) << hi.output;
  EXPECT_GT(discarded(), before);
  EXPECT_LE(discarded(), before + 5);
  auto un = runCommand(cli("db undo " + m));
  ASSERT_EQ(un.status, 0) << un.output;
  EXPECT_EQ(discarded(), before);
  EXPECT_NE(runCommand(cli("db history " + m)).output.find("[undone]"), std::string::npos);
  expectFailure("db discard " + m + " --sentence t001 --frames 7-3 --reason x", "7-3");
  expectFailure("db move-boundary " + m + " --sentence t001 --index 1 --time 99", "inside the two segments");
  auto sh = runCommand(cli("db sheet " + m + " --sentence t002 --frames 4 -o " + q(dir / "sheet-db.png")));
  ASSERT_EQ(sh.status, 0) << sh.output;
  cv::Mat sheetDb = cv::imread((dir / "sheet-db.png").string());
  EXPECT_EQ(sheetDb.cols, 4 * 160);
  auto sa = runCommand(cli("db sample " + m + " --sentence t001 --frame 10 -o " + q(dir / "mouth.png")));
  ASSERT_EQ(sa.status, 0) << sa.output;
  EXPECT_FALSE(cv::imread((dir / "mouth.png").string()).empty());
  EXPECT_EQ(runCommand(cli("db visemes " + m)).status, 0);
  // Unit selection over the model, from a sentence's labels.
  auto se = runCommand(cli("select --model " + m + " --phonemes " + q(dir / "t/truth/t001.phn") + " --fps 30 --dump " +
                           q(dir / "path.tsv") + " -o " + q(dir / "script.json")));
  ASSERT_EQ(se.status, 0) << se.output;
  EXPECT_NE(se.output.find("segments"), std::string::npos) << se.output;
  const std::string tsv = thead::test::readBytes(dir / "path.tsv");
  EXPECT_EQ(tsv.rfind("frame\ttarget\tchosen\taccumulated", 0), 0u) << tsv.substr(0, 80);
  EXPECT_NE(thead::test::readBytes(dir / "script.json").find("thead-animation-script"), std::string::npos);
  auto ev = runCommand(cli("evaluate --model " + m + " --leave-one-out --plots " + q(dir / "loo")));
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_NE(ev.output.find("mean over 2 sentences"), std::string::npos) << ev.output;
  EXPECT_NE(ev.output.find("acoustic target (each sentence's own sound) in 2 of 2"), std::string::npos) << ev.output;
  EXPECT_FALSE(cv::imread((dir / "loo/t001.png").string()).empty());
  // The recording beside its synthesis, as the preview exports it: an MP4 with the session's sound.
  auto sbs =
      runCommand(cli("evaluate --model " + m + " --leave-one-out --sentence t001 --side-by-side " + q(dir / "pairs")));
  ASSERT_EQ(sbs.status, 0) << sbs.output;
  EXPECT_NE(sbs.output.find("sound from"), std::string::npos) << sbs.output;
  const auto pairProbe =
      runCommand("ffprobe -v error -show_entries stream=codec_type -of csv=p=0 " + q(dir / "pairs" / "t001.mp4"));
  EXPECT_EQ(pairProbe.output, "video\naudio\n") << pairProbe.output;
  expectFailure("evaluate --model " + m + " --sweep skip=0.1:0.2:0.1 --side-by-side " + q(dir / "x"),
                "--side-by-side goes with --leave-one-out");
  auto off = runCommand(cli("evaluate --model " + m + " --leave-one-out --acoustic-neighbours 0"));
  EXPECT_NE(off.output.find("no acoustic target"), std::string::npos) << off.output;
  // The sound of a model's frames again from its session (for models built before it was stored).
  auto ac = runCommand(cli("build-db " + q(dir / "t") + " -o " + m + " --acoustics-only"));
  ASSERT_EQ(ac.status, 0) << ac.output;
  EXPECT_NE(ac.output.find("acoustics: 2 sentences"), std::string::npos) << ac.output;
  expectFailure("build-db " + q(dir / "t") + " -o " + q(dir / "no-model") + " --acoustics-only", "no-model");
  expectFailure("build-db " + q(dir / "t") + " -o " + q(dir / "no-model") + " --resolution-scale 9",
                "resolution-scale");
  expectFailure("build-db " + q(dir / "t") + " -o " + q(dir / "no-model") + " --base-minutes -1", "base-minutes");
  expectFailure("evaluate --model " + m + " --leave-one-out --acoustic-share 2", "acoustic-share");
  expectFailure("evaluate --model " + m + " --leave-one-out --continuations -1", "continuations");
  // The thesis's beam (no continuations) and a sweep of their number.
  auto thesis = runCommand(cli("evaluate --model " + m + " --leave-one-out --continuations 0"));
  EXPECT_EQ(thesis.status, 0) << thesis.output;
  // The same through a settings file (as thead-preview saves it), and a flag over the file.
  thead::test::writeBytes(dir / "thesis.json",
                          R"({"format": "thead-search-settings", "version": 1, "settings": {"continuations": 0}})");
  auto fromFile = runCommand(cli("evaluate --model " + m + " --leave-one-out --settings " + q(dir / "thesis.json")));
  ASSERT_EQ(fromFile.status, 0) << fromFile.output;
  auto meanLine = [](const std::string& out) { return out.substr(out.find("mean over")); };
  EXPECT_EQ(meanLine(fromFile.output), meanLine(thesis.output));
  auto overridden = runCommand(
      cli("evaluate --model " + m + " --leave-one-out --settings " + q(dir / "thesis.json") + " --continuations 10"));
  ASSERT_EQ(overridden.status, 0) << overridden.output;
  EXPECT_EQ(meanLine(overridden.output),
            meanLine(runCommand(cli("evaluate --model " + m + " --leave-one-out")).output));
  thead::test::writeBytes(dir / "bad.json", R"({"format": "thead-search-settings", "settings": {"visual_wieght": 1}})");
  expectFailure("evaluate --model " + m + " --leave-one-out --settings " + q(dir / "bad.json"), "visual_wieght");
  expectFailure("synth --model " + m + " hello -o " + q(dir / "x.mp4") + " --settings " + q(dir / "bad.json"),
                "bad.json");
  auto cs = runCommand(cli("evaluate --model " + m + " --sweep continuations=0:10:10 --plots " + q(dir / "sweep-c")));
  ASSERT_EQ(cs.status, 0) << cs.output;
  const std::string continued = thead::test::readBytes(dir / "sweep-c/sweep-continuations.tsv");
  EXPECT_EQ(continued.rfind("continuations\tsentences\tcorrelation", 0), 0u) << continued;
  EXPECT_EQ(std::count(continued.begin(), continued.end(), '\n'), 3) << "a header and two values";
  // Searched at the recording's 25 fps, the script at 30 fps: six output frames for five.
  const std::string script = thead::test::readBytes(dir / "script.json");
  EXPECT_NE(script.find("\"fps\": 30.0,\n \"recorded_fps\": 25.0"), std::string::npos) << script.substr(0, 200);
  const auto outFrames = std::count(script.begin(), script.end(), '{') - 1;
  const auto searched = std::count(tsv.begin(), tsv.end(), '\n') - 1;
  EXPECT_NEAR(static_cast<double>(outFrames), searched * 30.0 / 25.0, 1.0);
  auto sw = runCommand(cli("evaluate --model " + m + " --sweep maxlen=5:25:10 --plots " + q(dir / "sweep")));
  ASSERT_EQ(sw.status, 0) << sw.output;
  const std::string table = thead::test::readBytes(dir / "sweep/sweep-maxlen.tsv");
  EXPECT_EQ(table.rfind("maxlen\tsentences\tcorrelation", 0), 0u) << table;
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 4) << "a header and three values";
  cv::Mat sweepPlot = cv::imread((dir / "sweep/sweep-maxlen.png").string());
  EXPECT_EQ(sweepPlot.cols, 1200);
  EXPECT_EQ(sweepPlot.rows, 3 * 380);
  expectFailure("evaluate --model " + m + " --sweep speed=1:2:1", "skip, visual");
  expectFailure("evaluate --model " + m + " --sweep skip=0.2:0.1:0.01", "A:B:STEP");
  expectFailure("select --model " + m, "--phonemes");
  expectFailure("db stats " + q(dir / "t"), "build-db");
  // The talent speaks a new sentence; its closures are checked; its head motions extracted.
  auto sy = runCommand(
      cli("synth --model " + m + " \"Bob made a map.\" -o " + q(dir / "bob.mp4") + " --script " + q(dir / "bob.json")));
  ASSERT_EQ(sy.status, 0) << sy.output;
  EXPECT_NE(sy.output.find("first frame after"), std::string::npos) << sy.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "bob.mp4"));
  EXPECT_NE(thead::test::readBytes(dir / "bob.json").find("\"mouth\""), std::string::npos);
  // The same command makes the same file (the video's figures must not move between runs).
  auto again = runCommand(cli("synth --model " + m + " \"Bob made a map.\" -o " + q(dir / "bob2.mp4")));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_TRUE(thead::test::readBytes(dir / "bob.mp4") == thead::test::readBytes(dir / "bob2.mp4"))
      << "two runs of the same synth made different MP4s";
  auto cl = runCommand(cli("closures " + m + " --suggest"));
  ASSERT_EQ(cl.status, 0) << cl.output;
  EXPECT_NE(cl.output.find("closures (m, b, p)"), std::string::npos) << cl.output;
  auto mo = runCommand(cli("db motions " + m + " -o " + q(dir / "motions.json")));
  EXPECT_EQ(mo.status, 0) << mo.output;
  EXPECT_NE(mo.output.find("pitch accents predicted"), std::string::npos) << mo.output;
  expectFailure("synth --model " + m + " -o " + q(dir / "none.mp4"), "say what to synthesize");
  expectFailure("synth --model " + m + " Hi -o " + q(dir / "none.mp4") + " --renderer 4d", "--renderer");
  EXPECT_FALSE(std::filesystem::exists(dir / "none.mp4"));
}

TEST(Cli, AnalyzeAndLabelKilledAtRandomPointsResumeToTheSameResult) {
  // The virtual talent's session, analysed and labelled in one go (the reference), and a copy
  // whose analyze and label runs are each killed (SIGKILL) twice at random points -- once k
  // sentences are done, k and a further delay drawn from a fixed seed -- then run to the end.
  TempDir dir;
  auto rec = runCommand(cli("talent record -o " + q(dir / "ref") + " --sentences 6 --size 320x240 --fps 25 --seed 5"));
  ASSERT_EQ(rec.status, 0) << rec.output;
  ASSERT_EQ(runCommand(cli("analyze-train " + q(dir / "ref"))).status, 0);
  std::filesystem::copy(dir / "ref", dir / "killed", std::filesystem::copy_options::recursive);
  for (const char* step : {"analyze", "session label"}) {
    auto ref = runCommand(cli(std::string(step) + " " + q(dir / "ref") + " --jobs 1"));
    ASSERT_EQ(ref.status, 0) << ref.output;
  }
  std::mt19937 random(29);
  struct Step {
    const char* command;
    const char* folder;  // what each sentence done leaves
    const char* ext;
    const char* name;  // in the batch's summary line
  };
  for (const Step& s :
       {Step{"analyze", "analysis", ".csv", "analyze"}, Step{"session label", "labels", ".phn", "label"}}) {
    const std::filesystem::path out = dir / "killed" / s.folder;
    auto doneCount = [&] {
      int n = 0;
      if (std::filesystem::is_directory(out))
        for (const auto& e : std::filesystem::directory_iterator(out)) n += e.path().extension() == s.ext;
      return n;
    };
    for (int kill = 0; kill < 2; ++kill) {
      const int k = doneCount() + 1 + static_cast<int>(random() % 2);
      const int extraMs = static_cast<int>(random() % 120);
      runCommand("(" + cli(std::string(s.command) + " " + q(dir / "killed") + " --jobs 1") +
                 " >/dev/null 2>&1 & pid=$!; for i in $(seq 1500); do n=$(ls " + q(out) + "/*" + s.ext +
                 " 2>/dev/null | wc -l); [ \"$n\" -ge " + std::to_string(k) + " ] && break; sleep 0.01; done; sleep " +
                 std::to_string(extraMs / 1000.0) + "; kill -9 $pid; wait $pid) 2>/dev/null; true");
    }
    const int before = doneCount();
    auto again = runCommand(cli(std::string(s.command) + " " + q(dir / "killed") + " --jobs 1"));
    ASSERT_EQ(again.status, 0) << again.output;
    int done = -1, skipped = -1;
    const size_t at = again.output.find(std::string(s.name) + ": ");
    ASSERT_NE(at, std::string::npos) << again.output;
    ASSERT_EQ(std::sscanf(again.output.c_str() + at + std::strlen(s.name) + 2, "%d done, %d skipped", &done, &skipped),
              2)
        << again.output;
    std::printf("%s killed twice: %d sentences' files left, then %d done, %d skipped\n", s.name, before, done, skipped);
    EXPECT_EQ(done + skipped, 6) << again.output;
    EXPECT_GE(skipped, before - 1) << "more than the sentence in flight was redone";
    EXPECT_GT(skipped, 0) << "the kills kept nothing";
    for (const auto& e : std::filesystem::directory_iterator(dir / "ref" / s.folder)) {
      const auto other = out / e.path().filename();
      ASSERT_TRUE(std::filesystem::exists(other)) << other;
      EXPECT_EQ(thead::test::readBytes(other), thead::test::readBytes(e.path()))
          << e.path().filename() << " differs from the uninterrupted run's";
    }
  }
}
