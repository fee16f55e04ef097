#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "../media/MediaTestFiles.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Parallel.h"
#include "thead/base/Text.h"
#include "thead/session/Import.h"

using namespace thead::core;
using thead::test::TempDir;
namespace fs = std::filesystem;

TEST(Session, CreateSaveOpenRoundTrip) {
  TempDir dir;
  Session s = Session::create(dir / "s", "talent");
  Sentence a;
  a.id = "a1";
  a.video = "video/a1.mpg";
  a.transcript = "Z\xC3\xBCrich \"zoo\"";
  a.frames = 75;
  s.add(a);
  s.setStep("a1", "import", StepStatus::Failed, "no sound");
  s.save();
  Session t = Session::open(dir / "s");
  ASSERT_EQ(t.sentences().size(), 1u);
  EXPECT_EQ(t.name(), "talent");
  EXPECT_EQ(t.sentences()[0].transcript, a.transcript);
  EXPECT_EQ(t.sentences()[0].frames, 75);
  ASSERT_NE(t.sentences()[0].step("import"), nullptr);
  EXPECT_EQ(t.sentences()[0].step("import")->status, StepStatus::Failed);
  EXPECT_EQ(t.sentences()[0].step("import")->message, "no sound");
  EXPECT_EQ(t.resolve("video/a1.mpg"), t.root() / "video/a1.mpg");
  EXPECT_THROW(Session::create(dir / "s", "again"), DataError);
}

TEST(Session, NamesItsFilesInOnePlace) {
  TempDir dir;
  const Session s = Session::create(dir / "s", "layout");
  EXPECT_EQ(s.analysisCsv("bbaf2n"), dir / "s" / "analysis" / "bbaf2n.csv");
  EXPECT_EQ(s.truthCsv("t001"), dir / "s" / "truth" / "t001.csv");
  EXPECT_EQ(s.trainingFile(), dir / "s" / "analysis-training.json");
  EXPECT_EQ(Session::labelsFile("bbaf2n", ".phn"), std::filesystem::path("labels") / "bbaf2n.phn");
  EXPECT_EQ(SessionLayout::truthLabelsFile("t001"), std::filesystem::path("truth") / "t001.phn");
  // A copy of the layout names the same files (what batch work uses from its threads).
  const SessionLayout copy = s.layout();
  EXPECT_EQ(copy.analysisCsv("x"), s.analysisCsv("x"));
}

TEST(Parallel, RunsEveryItemOnceAndStopsTakingWhenAsked) {
  std::vector<std::atomic<int>> runs(500);
  const size_t taken = parallelFor(runs.size(), 4, [&](size_t i) { ++runs[i]; });
  EXPECT_EQ(taken, runs.size());
  for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
  EXPECT_EQ(workerCount(4, 2), 2);  // never more workers than items
  EXPECT_EQ(workerCount(3, 0), 1);
  EXPECT_GE(workerCount(0, 100), 1);
  // A stop ends the taking: no item starts after it says so.
  std::atomic<int> started{0};
  const size_t some = parallelFor(
      1000, 2, [&](size_t) { ++started; }, [&] { return started.load() >= 10; });
  EXPECT_LT(some, 1000u);
  EXPECT_EQ(static_cast<size_t>(started.load()), some);
  EXPECT_LE(started.load(), 11);  // the other worker may have taken one as the first reached 10
}

TEST(Session, AudioVideoOffsetsAreSavedPerSentenceAndForTheSession) {
  TempDir dir;
  Session s = Session::create(dir / "s", "talent");
  for (const char* id : {"a", "b"}) {
    Sentence x;
    x.id = id;
    s.add(x);
  }
  EXPECT_EQ(s.avOffsetOf(*s.find("a")).count(), 0.0);
  s.setAvOffset(Seconds(0.02));
  s.find("b")->avOffset = Seconds(-0.04);
  s.save();
  Session t = Session::open(dir / "s");
  EXPECT_DOUBLE_EQ(t.avOffset().count(), 0.02);
  EXPECT_DOUBLE_EQ(t.avOffsetOf(*t.find("a")).count(), 0.02);
  EXPECT_DOUBLE_EQ(t.avOffsetOf(*t.find("b")).count(), -0.04);
  EXPECT_FALSE(t.find("a")->avOffset.has_value());
}

TEST(Session, SaysWhetherItsSpeechIsSynthetic) {
  TempDir dir;
  Session s = Session::create(dir / "s", "talent");
  EXPECT_FALSE(s.syntheticSpeech());  // a person's recordings unless told
  s.save();
  EXPECT_FALSE(Session::open(dir / "s").syntheticSpeech());
  s.setSyntheticSpeech(true);
  s.save();
  EXPECT_TRUE(Session::open(dir / "s").syntheticSpeech());
  EXPECT_NE(thead::test::readBytes(dir / "s" / "session.json").find("\"speech\": \"synthetic\""), std::string::npos);
}

TEST(Session, PathsCannotLeaveTheSession) {
  EXPECT_TRUE(Session::isInside("video/a.mpg"));
  EXPECT_TRUE(Session::isInside("video/../audio/a.wav"));
  EXPECT_FALSE(Session::isInside("../a.mpg"));
  EXPECT_FALSE(Session::isInside("video/../../a.mpg"));
  EXPECT_FALSE(Session::isInside("/etc/passwd"));
  TempDir dir;
  Session s = Session::create(dir.path(), "x");
  Sentence bad;
  bad.id = "b";
  bad.video = "../outside.mpg";
  EXPECT_THROW(s.add(bad), DataError);
  EXPECT_THROW(s.resolve("/tmp/x"), DataError);
  Sentence dup;
  dup.id = "d";
  s.add(dup);
  EXPECT_THROW(s.add(dup), DataError);
}

TEST(Session, BadManifestsAreClearErrors) {
  TempDir dir;
  EXPECT_THROW(Session::open(dir.path()), IoError);
  auto manifest = dir / "session.json";
  auto expectBad = [&](const std::string& text, const std::string& fragment) {
    thead::test::writeBytes(manifest, text);
    try {
      Session::open(dir.path());
      ADD_FAILURE() << text;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("session.json"), std::string::npos) << e.what();
    }
  };
  expectBad("{ not json", "not valid JSON");
  expectBad("{\"format\": \"other\"}", "not a thead session");
  expectBad("{\"format\": \"thead-session\", \"version\": 99}", "newer thead");
  expectBad("{\"format\": \"thead-session\", \"version\": 1, \"sentences\": [{\"id\": \"a\", \"video\": \"../../x\"}]}",
            "leaves the session");
  expectBad("{\"format\": \"thead-session\", \"version\": 1, \"sentences\": [{\"id\": \"a\"}, {\"id\": \"a\"}]}",
            "two sentences");
  expectBad("{\"format\": \"thead-session\", \"version\": 1, \"sentences\": [{\"video\": \"x\"}]}", "unexpected");
  expectBad("{\"format\": \"thead-session\", \"version\": 1, \"speech\": \"robot\"}", "\"speech\" must be");
}

namespace {
Session sessionWith(const fs::path& dir, int n) {
  Session s = Session::create(dir, "batch");
  for (int i = 0; i < n; ++i) {
    Sentence st;
    st.id = "s" + std::to_string(i);
    s.add(st);
  }
  s.save();
  return s;
}
}  // namespace

TEST(BatchRunner, RunsInParallelReportsFailuresAndSavesEachOutcome) {
  TempDir dir;
  Session s = sessionWith(dir / "s", 20);
  std::atomic<int> running{0}, maxRunning{0};
  std::vector<std::string> reported;
  BatchOptions o;
  o.jobs = 3;
  NullProgress np;
  BatchReport r = runBatch(
      s, "label",
      [&](Sentence& st) {
        int now = ++running;
        maxRunning = std::max(maxRunning.load(), now);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        --running;
        st.frames = 10;
        if (st.id == "s7") throw DataError("bad audio", ErrorContext::inFile("s7.wav"));
        if (st.id == "s9") return StepOutcome::failure("no transcript");
        return StepOutcome::success();
      },
      o, np, [&](const BatchFailure& f) { reported.push_back(f.id + ": " + f.message); });
  EXPECT_EQ(r.total, 20);
  EXPECT_EQ(r.done, 18);
  EXPECT_EQ(r.failed, 2);
  EXPECT_GE(maxRunning.load(), 2);
  EXPECT_LE(maxRunning.load(), 3);
  ASSERT_EQ(reported.size(), 2u);
  EXPECT_NE(r.summary().find("18 done"), std::string::npos);
  // Everything is on disk already.
  Session reopened = Session::open(dir / "s");
  EXPECT_EQ(reopened.find("s7")->step("label")->status, StepStatus::Failed);
  EXPECT_EQ(reopened.find("s7")->step("label")->message, "s7.wav: bad audio");
  EXPECT_EQ(reopened.find("s3")->step("label")->status, StepStatus::Done);
  EXPECT_EQ(reopened.find("s3")->frames, 10);
  EXPECT_EQ(reopened.find("s7")->frames, 0);  // a failure changes nothing but its status
}

TEST(BatchRunner, ResumesAfterAStopWithoutRedoingFinishedWork) {
  TempDir dir;
  {
    Session s = sessionWith(dir / "s", 10);
    CancellableProgress cancel;
    std::atomic<int> calls{0};
    BatchOptions o;
    o.jobs = 1;
    runBatch(
        s, "analyze",
        [&](Sentence&) {
          if (++calls == 4) cancel.cancel();
          return StepOutcome::success();
        },
        o, cancel);
    EXPECT_EQ(calls.load(), 4);
  }
  Session s = Session::open(dir / "s");
  std::vector<std::string> redone;
  std::mutex redoneMutex;  // the work runs on several threads
  NullProgress np;
  BatchReport r = runBatch(
      s, "analyze",
      [&](Sentence& st) {
        std::lock_guard<std::mutex> lock(redoneMutex);
        redone.push_back(st.id);
        return StepOutcome::success();
      },
      {}, np);
  EXPECT_EQ(r.skipped, 4);
  EXPECT_EQ(r.done, 6);
  EXPECT_EQ(redone.size(), 6u);
  EXPECT_EQ(std::count(redone.begin(), redone.end(), "s0"), 0);
}

TEST(Import, PlainFolderWithBadItemsLeftOut) {
  const auto& videos = thead::test::generatedVideos();
  if (videos.empty()) GTEST_SKIP() << "ffmpeg is not installed";
  TempDir dir;
  fs::path src = dir / "src";
  fs::create_directories(src);
  fs::copy_file(videos[0].path, src / "good1.mpg");
  writeTextFile(src / "good1.txt", "the first sentence\n");
  fs::copy_file(videos[3].path, src / "good2.mp4");
  writeTextFile(src / "good2.txt", "the second sentence");
  fs::copy_file(videos[0].path, src / "notext.mpg");                  // no transcript
  thead::test::writeBytes(src / "broken.mp4", "not a video at all");  // unreadable
  writeTextFile(src / "broken.txt", "words");
  auto silent = src / "silent.mp4";  // no sound track and no WAV
  ASSERT_EQ(thead::test::runCommand("ffmpeg -v error -y -f lavfi -t 1 -i testsrc=size=160x120:rate=25 -c:v libx264 "
                                    "-preset ultrafast '" +
                                    silent.string() + "'")
                .status,
            0);
  writeTextFile(src / "silent.txt", "words");
  auto withWav = src / "dubbed.mp4";  // no sound track but a WAV beside it
  fs::copy_file(silent, withWav);
  writeTextFile(src / "dubbed.txt", "dubbed words");
  ASSERT_EQ(thead::test::runCommand("ffmpeg -v error -y -f lavfi -t 1 -i sine=sample_rate=16000 '" +
                                    (src / "dubbed.wav").string() + "'")
                .status,
            0);

  ImportOptions o;
  o.batch.jobs = 2;
  NullProgress np;
  std::vector<std::string> lines;
  ImportReport r =
      importRecordings(src, dir / "session", o, np, [&](const BatchFailure& f) { lines.push_back(f.message); });
  EXPECT_EQ(r.found, 6);
  EXPECT_EQ(r.imported, 3);
  ASSERT_EQ(r.leftOut.size(), 3u);
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  EXPECT_NE(all.find("notext.mpg: no transcript"), std::string::npos) << all;
  EXPECT_NE(all.find("broken.mp4"), std::string::npos) << all;
  EXPECT_NE(all.find("silent.mp4: the video has no sound track"), std::string::npos) << all;
  Session s = Session::open(dir / "session");
  ASSERT_NE(s.find("good1"), nullptr);
  EXPECT_EQ(s.find("good1")->transcript, "the first sentence");
  EXPECT_EQ(s.find("good1")->frames, 60);
  EXPECT_TRUE(fs::exists(s.resolve(s.find("good1")->video)));
  EXPECT_TRUE(fs::exists(s.resolve(s.find("good1")->video).string() + ".thmap"));  // indexed in place
  ASSERT_NE(s.find("dubbed"), nullptr);
  EXPECT_EQ(s.find("dubbed")->audio, "audio/dubbed.wav");
  EXPECT_EQ(s.find("broken"), nullptr);
  EXPECT_FALSE(fs::exists(dir / "session/video/broken.mp4"));  // left out entirely
}

TEST(Import, GridClipsWithATruncatedOne) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  TempDir dir;
  fs::path src = dir / "src";
  fs::create_directories(src);
  for (const char* id : {"bbaf2n", "bbaf4p", "bbal7s"}) {
    fs::copy_file(grid / (std::string(id) + ".mpg"), src / (std::string(id) + ".mpg"));
    fs::copy_file(grid / (std::string(id) + ".align"), src / (std::string(id) + ".align"));
  }
  std::string bytes = thead::test::readBytes(grid / "bbal9a.mpg");
  thead::test::writeBytes(src / "bbal9a.mpg", bytes.substr(0, bytes.size() / 2));
  fs::copy_file(grid / "bbal9a.align", src / "bbal9a.align");
  fs::copy_file(grid / "bbaf2n.mpg", src / "orphan.mpg");  // no alignment
  ImportOptions o;
  o.layout = ImportLayout::Grid;
  NullProgress np;
  ImportReport r = importRecordings(src, dir / "s", o, np);
  EXPECT_EQ(r.found, 5);
  EXPECT_EQ(r.imported, 3);
  std::string all;
  for (const auto& l : r.leftOut) all += l.message + "\n";
  EXPECT_NE(all.find("orphan.mpg: no orphan.align"), std::string::npos) << all;
  EXPECT_NE(all.find("bbal9a.mpg: the video lasts"), std::string::npos) << all;
  Session s = Session::open(dir / "s");
  EXPECT_EQ(s.find("bbaf2n")->transcript, "bin blue at f two now");
  EXPECT_EQ(s.find("bbaf2n")->labels, "labels/bbaf2n.align");
  EXPECT_EQ(s.find("bbaf2n")->frames, 75);
}
