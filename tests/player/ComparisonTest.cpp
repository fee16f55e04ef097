// A recorded sentence against its synthesis (the preview's "Against a recording"): the
// recording's sound in step with its frames, the side-by-side MP4, and the cancellable open and
// plan the preview runs behind its progress bar. On the apps' virtual-talent fixture.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/media/Audio.h"
#include "thead/media/Probe.h"
#include "thead/media/VideoReader.h"
#include "thead/model/GenericHead.h"
#include "thead/player/Preview.h"
#include "thead/player/TalkingHead.h"
#include "thead/session/Session.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr double kSideBySidePsnrDb = 30;  // each half of a decoded side-by-side frame against its render (crf 18)

/// Cancels at its first report (or at once).
class CancelAt final : public ProgressSink {
 public:
  explicit CancelAt(int reports) : after_(reports) {}
  void report(double, std::string_view) override { ++reports_; }
  bool cancelRequested() const override { return reports_ >= after_; }
  int reports() const { return reports_; }

 private:
  int after_, reports_ = 0;
};

/// Counts the reports and never cancels.
class Counting final : public ProgressSink {
 public:
  void report(double f, std::string_view) override { ++n, last = f; }
  int n = 0;
  double last = -1;
};

double psnrOf(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  d.convertTo(d, CV_32F);
  d = d.mul(d);
  const cv::Scalar s = cv::mean(d);
  return 10 * std::log10(255.0 * 255.0 / std::max(1e-6, (s[0] + s[1] + s[2]) / 3));
}

struct Talent {
  fs::path dir;
  std::unique_ptr<TalkingHead> th;
  Talent() : dir(test::talentAppFixture()) {
    th = std::make_unique<TalkingHead>(TalkingHead::open(dir / "m", buildGenericHead()));
  }
};

Talent& talent() {
  static Talent t;
  return t;
}

}  // namespace

TEST(RecordingComparison, TheRecordingsSoundComesWithItsFramesInStep) {
  const TalkingHead& th = *talent().th;
  const std::string id = th.selection().sequenceNames.at(1);
  const RecordingComparison c = compareWithRecording(th, id, SelectionOptions{});
  std::printf("%s; %s\n", c.summary().c_str(), c.soundNote.c_str());
  ASSERT_FALSE(c.sound.samples.empty()) << c.soundNote;
  EXPECT_NE(c.soundNote.find("sound from"), std::string::npos);
  const double seconds = c.recorded.size() / c.fps;
  EXPECT_NEAR(c.sound.duration().count(), seconds, 1.0 / c.sound.sampleRate);
  // Frame k's sound is the session's at that frame's recording time.
  const Session s = Session::open(talent().dir / "s");
  const Sentence& rec = *s.find(id);
  AudioDecodeOptions o;
  o.sampleRate = c.sound.sampleRate;
  const AudioBuffer all = decodeAudio(s.resolve(rec.audio.empty() ? rec.video : rec.audio), o);
  const size_t k = c.recorded.size() / 2;
  const double t = th.frame(c.recorded[k].mouth).time - s.avOffsetOf(rec).count();
  const int64_t from = all.sampleAt(Seconds(t)), to = std::lround(k / c.fps * c.sound.sampleRate);
  int same = 0;
  for (int64_t i = 0; i < 200; ++i) same += c.sound.samples[to + i] == all.samples[from + i];
  EXPECT_EQ(same, 200) << "frame " << k << "'s sound";
}

TEST(RecordingComparison, WithoutItsSessionThereIsNoSoundAndTheNoteSaysWhy) {
  test::TempDir tmp;
  test::copyFolder(talent().dir / "m", tmp.path() / "moved");  // no session beside it, none at the recorded path
  const TalkingHead th = TalkingHead::open(tmp.path() / "moved", buildGenericHead());
  const fs::path recorded = th.database().sessionDir();
  if (fs::exists(recorded)) GTEST_SKIP() << "the fixture's session is still at " << recorded;
  const RecordingComparison c = compareWithRecording(th, th.selection().sequenceNames.front(), SelectionOptions{});
  std::printf("%s\n", c.soundNote.c_str());
  EXPECT_TRUE(c.sound.samples.empty());
  EXPECT_NE(c.soundNote.find("no longer at"), std::string::npos);
  EXPECT_FALSE(c.recorded.empty()) << "the pictures and figures do not need the sound";
}

TEST(RecordingComparison, TheSideBySideVideoShowsBothWithTheSound) {
  const TalkingHead& th = *talent().th;
  const RecordingComparison c = compareWithRecording(th, th.selection().sequenceNames.at(2), SelectionOptions{});
  test::TempDir tmp;
  const fs::path out = tmp.path() / "pair.mp4";
  NullProgress np;
  const ComparisonVideoReport r = writeComparisonVideo(th, c, out, np);
  std::printf("side by side: %lld frames, %.2f s to write\n", static_cast<long long>(r.frames), r.seconds);
  EXPECT_TRUE(r.withSound);
  const MediaInfo info = probeMedia(out);
  ASSERT_TRUE(info.video && info.audio);
  const int w = th.camera().width / 2 * 2;
  EXPECT_EQ(info.video->width, 2 * w);
  EXPECT_EQ(info.video->frameCount, static_cast<int64_t>(c.recorded.size()));
  EXPECT_NEAR(info.audio->duration.count(), c.recorded.size() / c.fps, 1.5 / c.fps);
  // The left half is the recording, the right the synthesis.
  auto reader = VideoReader::open(out);
  const size_t k = c.recorded.size() / 2;
  const cv::Mat f = reader->frame(static_cast<int64_t>(k));
  const auto renderer = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD);
  const int top = f.rows - th.camera().height / 2 * 2;  // the caption band
  const cv::Rect half(0, top, w, f.rows - top);
  const cv::Mat rec = renderer->render(c.recorded[k])(cv::Rect(0, 0, w, half.height));
  const cv::Mat syn = renderer->render(c.synthesized[k])(cv::Rect(0, 0, w, half.height));
  const double left = psnrOf(f(half), rec), right = psnrOf(f(half + cv::Point(w, 0)), syn);
  std::printf("frame %zu: left against the recording %.1f dB, right against the synthesis %.1f dB\n", k, left, right);
  EXPECT_GT(left, kSideBySidePsnrDb);
  EXPECT_GT(right, kSideBySidePsnrDb);
  // Cancelled: no file.
  CancelAt now(0);
  const fs::path cancelled = tmp.path() / "cancelled.mp4";
  EXPECT_TRUE(writeComparisonVideo(th, c, cancelled, now).cancelled);
  EXPECT_FALSE(fs::exists(cancelled));
}

TEST(TalkingHead, OpeningReportsItsStagesAndStopsWhenCancelled) {
  const fs::path m = talent().dir / "m";
  Counting counting;
  EXPECT_TRUE(TalkingHead::open(m, buildGenericHead(), counting).has_value());
  EXPECT_GE(counting.n, 4);
  EXPECT_EQ(counting.last, 1.0);
  CancelAt first(1);
  EXPECT_FALSE(TalkingHead::open(m, buildGenericHead(), first).has_value());
}

TEST(Preview, ACancelledPlanHasNothingToShow) {
  CancelAt first(1);
  const PreviewResult r = planPreview(*talent().th, SpeechInput::fromText("Bob bought a big blue bag."), {}, &first);
  EXPECT_TRUE(r.cancelled);
  EXPECT_TRUE(r.frames.empty());
  Counting counting;
  const PreviewResult whole =
      planPreview(*talent().th, SpeechInput::fromText("Bob bought a big blue bag."), {}, &counting);
  EXPECT_FALSE(whole.cancelled);
  EXPECT_FALSE(whole.frames.empty());
  EXPECT_GE(counting.n, 3);
}

TEST(TalkingHead, OpensOneStateOfAModelTheClosureCorrectorIsEditing) {
  test::TempDir tmp;
  const fs::path m = tmp.path() / "m";
  test::copyFolder(talent().dir / "m", m);
  ModelDatabase editor = ModelDatabase::open(m);
  const std::string s = editor.frames().front().sentence;
  const auto segs = editor.segments(s);
  size_t i = 0;
  while (i + 1 < segs.size() && segs[i].first == "sil") ++i;
  ASSERT_GT(i, 0u);
  // Labels of the sentence as the search sees them and as the frames say, in one opened head.
  auto labelsOf = [&](const TalkingHead& th) {
    std::string search, frames;
    const SelectionDatabase& db = th.selection();
    const int32_t seq = db.sequenceOf(s);
    for (size_t e = 0; e < db.size(); ++e)
      if (db.sequence[e] == seq) search += std::string(phonemeName(static_cast<Phoneme>(db.phoneme[e]))) + " ";
    for (const auto& f : th.frames())
      if (f.sentence == s) frames += std::string(phonemeName(f.phoneme)) + " ";
    return std::make_pair(search, frames);
  };
  const auto before = labelsOf(TalkingHead::open(m, buildGenericHead()));
  ASSERT_EQ(before.first, before.second);
  std::atomic<bool> stop{false};
  std::atomic<int> edits{0};
  std::thread corrector([&] {
    ModelDatabase db = ModelDatabase::open(m);
    while (!stop.load()) {
      db.moveBoundary(s, static_cast<int>(i - 1), Seconds(segs[i].second.begin.count() - 0.06));
      db.undo();
      edits += 2;
    }
  });
  int opened = 0, afterEdit = 0, consistent = 0;
  for (; opened < 8; ++opened) {
    const auto l = labelsOf(TalkingHead::open(m, buildGenericHead()));
    EXPECT_EQ(l.first, l.second) << "the search and the frames of one state";
    afterEdit += l.first != before.first, consistent += l.first == l.second;
  }
  stop = true;
  corrector.join();
  std::printf("%d opens while %d edits were committed: %d saw the moved boundary, %d of one state\n", opened,
              edits.load(), afterEdit, consistent);
  EXPECT_GT(edits.load(), 0);
}
