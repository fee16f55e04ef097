// The talent model: normalized samples, masks, PCA, the compressed archive, the statistics for
// unit selection, and scrubbing with undo/redo and crash safety. The data: a virtual-talent
// session (exact truth), its ground truth standing in for the analysis.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "TestSupport.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Error.h"
#include "thead/database/BuildModel.h"
#include "thead/database/ClosureReview.h"
#include "thead/database/ModelDatabase.h"
#include "thead/media/SampleCodec.h"
#include "thead/media/VideoReader.h"
#include "thead/model/GenericHead.h"
#include "thead/phonetics/VisemeHierarchy.h"
#include "thead/samples/AlphaMask.h"
#include "thead/samples/Pca.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

// Goals of the issue (on the virtual talent's mouth samples) and tolerances.
constexpr double kMaxBitsPerPixel = 0.25;
constexpr double kMinMeanPsnrDb = 38.0;
constexpr double kMinPcaVariance = 0.95;
constexpr double kMouthStaysPutPx = 0.6;  // std of the lip centre across frames, normalized view
constexpr double kMouthMovesPx = 5.0;     // ... which in the frames themselves moves at least this
constexpr double kWidthAgreesPx = 2.5;    // lip extent in the normalized view against the truth
constexpr double kFeatureMm = 0.5;        // geometric features from exact points against the truth
constexpr double kEyeCorrelation = 0.85;  // eye opening in the samples against the true lid gap (measured 0.91)
constexpr double kClosedEyeMm = 2.0;      // a closed eye measures under this

const std::vector<std::string> kSentences{"Peter picked a peck of pickled peppers.", "Bob bought a big blue map.",
                                          "Father saw a large car at the farm."};

class ModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    head_ = new HeadModel(buildGenericHead());
    TalentRecordOptions o;
    o.seed = 4;
    NullProgress np;
    auto rec = recordTalentSession(session(), kSentences, *head_, o, np);
    ASSERT_EQ(rec.batch.done, 3);
    Session s = Session::open(session());
    truthAsAnalysis(s);
    report_ = new BuildModelReport(
        buildModel({s, readCalibration(session() / "calibration.json"), *head_, defaultMaskContours(*head_), model()},
                   BuildModelOptions{}, np));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete head_;
    delete dir_;
  }
  static fs::path session() { return dir_->path() / "s"; }
  static fs::path model() { return dir_->path() / "m"; }
  /// A private copy of the model for tests that edit it.
  static fs::path copyModel(const std::string& name) {
    fs::path c = dir_->path() / name;
    fs::remove_all(c);
    fs::copy(model(), c, fs::copy_options::recursive);
    return c;
  }
  static test::TempDir* dir_;
  static HeadModel* head_;
  static BuildModelReport* report_;
};
test::TempDir* ModelTest::dir_ = nullptr;
HeadModel* ModelTest::head_ = nullptr;
BuildModelReport* ModelTest::report_ = nullptr;

/// Lip pixels of a talent picture: the painted lips are much redder than the skin, in light and
/// in shade (a chromatic test: red over green relative to red).
cv::Mat lipMask(const cv::Mat& bgr) {
  cv::Mat m(bgr.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      if (p[2] > 60 && p[2] - p[1] > 0.38 * p[2]) m.at<uint8_t>(y, x) = 255;
    }
  return m;
}

/// A sentence's frame rate as the catalog has it (read with the sqlite3 tool's library).
double readSentenceRate(const fs::path& model, const std::string& id) {
  auto r = test::runCommand("sqlite3 '" + (model / "catalog.sqlite").string() +
                            "' \"SELECT fps FROM sentences WHERE id = '" + id + "'\"");
  return r.status == 0 ? std::atof(r.output.c_str()) : -1;
}

double stddev(const std::vector<double>& v) {
  double m = std::accumulate(v.begin(), v.end(), 0.0) / v.size(), s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / v.size());
}

}  // namespace

TEST_F(ModelTest, BuildsEverySentenceAndFrame) {
  EXPECT_EQ(report_->failed, 0) << report_->summary();
  ModelDatabase db = ModelDatabase::open(model());
  ModelStatistics st = db.statistics();
  EXPECT_EQ(st.sentences, 3);
  int64_t frames = 0;
  const Session ses = Session::open(session());
  for (const auto& s : ses.sentences()) frames += s.frames;
  EXPECT_EQ(st.frames, frames);
  ASSERT_EQ(st.parts.size(), 4u);  // mouth, two eyes, base face
  for (const auto& p : st.parts) EXPECT_EQ(p.samples, frames) << p.name;
  EXPECT_TRUE(fs::exists(model() / "masks/mouth.png"));
  EXPECT_FALSE(fs::exists(model() / ".build")) << "the extraction files go once the model is written";
  EXPECT_EQ(readSentenceRate(model(), ses.sentences().front().id), 30.0);
}

TEST_F(ModelTest, NormalizedMouthStaysPutWhileTheHeadMoves) {
  ModelDatabase db = ModelDatabase::open(model());
  const ModelPart& mouth = db.part("mouth");
  const HeadModel& h = *head_;
  std::vector<double> normX, normY, frameX, widthErr;
  const Session ses = Session::open(session());
  for (const auto& s : ses.sentences()) {
    FaceTrack truth = readFaceTrackCsv(ses.truthCsv(s.id));
    const int il = truth.pointIndex("mouth-left"), ir = truth.pointIndex("mouth-right");
    size_t k = 0;
    for (const auto& f : db.frames(s.id)) {
      if (k++ % 3) continue;
      cv::Mat img = *db.sample("mouth", f.id);
      cv::Mat lips = lipMask(img);
      cv::Moments m = cv::moments(lips, true);
      ASSERT_GT(m.m00, 100) << "lips in the normalized mouth of " << s.id << " frame " << f.frame;
      normX.push_back(m.m10 / m.m00);
      normY.push_back(m.m01 / m.m00);
      const FaceFrame& t = truth.frames[f.frame];
      // The geometric features re-projected into the frontal frame match the truth.
      EXPECT_NEAR(f.mouthWidthMm, t.mouthWidthMm, kFeatureMm) << s.id << " frame " << f.frame;
      EXPECT_NEAR(f.openingMm, t.mouthHeightMm, kFeatureMm) << s.id << " frame " << f.frame;
      frameX.push_back(0.5 * (t.points[il].x + t.points[ir].x));
      // The lips' extent along x, against the true mouth width at the view's resolution.
      cv::Rect box = cv::boundingRect(lips);
      widthErr.push_back(box.width - t.mouthWidthMm * mouth.view.pxPerMm);
    }
  }
  ASSERT_GT(normX.size(), 50u);
  std::printf("lip centre across %zu frames: %.2f px (std) in the normalized view, %.2f px in the video\n",
              normX.size(), stddev(normX), stddev(frameX));
  EXPECT_LT(stddev(normX), kMouthStaysPutPx) << "the mouth moves sideways in the normalized view";
  EXPECT_GT(stddev(frameX), kMouthMovesPx) << "the head should move in the recording for this test to mean something";
  double meanErr = std::accumulate(widthErr.begin(), widthErr.end(), 0.0) / widthErr.size();
  EXPECT_LT(std::abs(meanErr), kWidthAgreesPx) << "the normalized view has the wrong scale";
  // The lip centre sits where the model's mouth is (the view's geometry is right).
  const glm::dvec3 ml = h.landmarkPosition("mouth-left"), mr = h.landmarkPosition("mouth-right");
  glm::dvec2 c = mouth.view.toPixel(glm::dvec2(0.5 * (ml.x + mr.x), 0.5 * (ml.y + mr.y)));
  double mx = std::accumulate(normX.begin(), normX.end(), 0.0) / normX.size();
  EXPECT_NEAR(mx, c.x, 1.5);
}

TEST_F(ModelTest, EyeOpeningFollowsTheLids) {
  // Measured in the normalized eye samples; the truth is the lid gap of the virtual talent.
  ModelDatabase db = ModelDatabase::open(model());
  const Session ses = Session::open(session());
  std::vector<double> x, y;
  int blinks = 0, blinksSeen = 0;
  for (const auto& s : ses.sentences()) {
    FaceTrack truth = readFaceTrackCsv(ses.truthCsv(s.id));
    for (const auto& f : db.frames(s.id)) {
      const double t = truth.frames[f.frame].eyeHeightMm;
      ASSERT_TRUE(std::isfinite(f.eyeHeightMm)) << s.id << " frame " << f.frame;
      x.push_back(t), y.push_back(f.eyeHeightMm);
      if (t < 0.5) ++blinks, blinksSeen += f.eyeHeightMm < kClosedEyeMm;
    }
  }
  double mx = std::accumulate(x.begin(), x.end(), 0.0) / x.size(),
         my = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i)
    sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx), syy += (y[i] - my) * (y[i] - my);
  const double r = sxy / std::sqrt(sxx * syy);
  std::printf(
      "eye opening against the true lid gap: correlation %.3f, mean %.1f mm against %.1f mm; %d of %d closed frames "
      "seen closed\n",
      r, my, mx, blinksSeen, blinks);
  ASSERT_GT(blinks, 0) << "the recording should have a blink";
  EXPECT_GT(r, kEyeCorrelation);
  EXPECT_EQ(blinksSeen, blinks);
}

TEST_F(ModelTest, CompressionMeetsTheGoalOnTheMouth) {
  ModelDatabase db = ModelDatabase::open(model());
  const ModelPart& p = db.part("mouth");
  const double bpp = 8.0 * p.archiveBytes / p.samples / (p.view.width * p.view.height);
  EXPECT_LE(bpp, kMaxBitsPerPixel);
  EXPECT_GE(p.meanPsnr, kMinMeanPsnrDb);
  // What the archive gives back is what was measured at build time: decode a few samples and
  // compare with the frames normalized again here, resampled as the build did (bicubic).
  EXPECT_EQ(db.sampleResampling(), Resampling::Cubic);
  Session s = Session::open(session());
  const Sentence& sen = s.sentences().front();
  auto reader = VideoReader::open(s.resolve(sen.video));
  PartNormalizer n(*head_, "mouth", p.view.pxPerMm, p.view.offsetMm);
  CameraIntrinsics cam = readCalibration(session() / "calibration.json");
  auto frames = db.frames(sen.id);
  for (size_t i : {size_t{0}, size_t{7}, frames.size() / 2, frames.size() - 1}) {
    cv::Mat original = n.normalize(reader->frame(frames[i].frame), frames[i].pose, cam, db.sampleResampling());
    cv::Mat stored = *db.sample("mouth", frames[i].id);
    EXPECT_NEAR(psnr(original, stored), db.samplePsnr("mouth", frames[i].id), 0.3) << "frame " << i;
  }
}

TEST_F(ModelTest, PcaKeepsTheVarianceAndDrawsEigenMouths) {
  ModelDatabase db = ModelDatabase::open(model());
  const ModelPart& p = db.part("mouth");
  EXPECT_GE(p.pcaVariance, kMinPcaVariance);
  EXPECT_GE(p.pcaComponents, 3);
  EXPECT_LE(p.pcaComponents, 30);
  cv::Mat sheet = cv::imread((model() / "eigen-mouth.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(sheet.empty());
  EXPECT_GT(sheet.cols, sheet.rows * 5);
  LabelledFeatures f = db.labelledFeatures();
  ASSERT_EQ(f.names.size(), 4u + p.pcaComponents);
  // The first component varies most.
  double v1 = 0, vLast = 0;
  for (const auto& r : f.rows) v1 += r[4] * r[4], vLast += r.back() * r.back();
  EXPECT_GT(v1, vLast);
}

TEST_F(ModelTest, VisemeDistancesAdaptToTheTalent) {
  ModelDatabase db = ModelDatabase::open(model());
  VisemeDistanceMatrix m = db.visemeDistanceMatrix();
  for (int a = 0; a < kPhonemeCount; ++a) {
    EXPECT_FLOAT_EQ(m.d[a][a], 0.f);
    for (int b = 0; b < kPhonemeCount; ++b) {
      EXPECT_FLOAT_EQ(m.d[a][b], m.d[b][a]);
      EXPECT_GE(m.d[a][b], 0.f);
      EXPECT_LE(m.d[a][b], 1.f);
    }
  }
  // Bilabials close the lips: they look alike, and unlike an open vowel.
  ASSERT_GT(m.samples[index(Phoneme::P)], 0);
  ASSERT_GT(m.samples[index(Phoneme::B)], 0);
  ASSERT_GT(m.samples[index(Phoneme::Aa)], 0);
  EXPECT_LT(m(Phoneme::P, Phoneme::B), m(Phoneme::P, Phoneme::Aa));
  EXPECT_LT(m(Phoneme::P, Phoneme::B), 0.5 * m(Phoneme::B, Phoneme::Aa));
}

TEST_F(ModelTest, FeatureWeightsFollowDiscrimination) {
  ModelDatabase db = ModelDatabase::open(model());
  auto w = db.featureWeights();
  ASSERT_GE(w.size(), 4u);
  double sum = 0;
  for (const auto& f : w) {
    EXPECT_GT(f.weight, 0) << f.name;
    EXPECT_GT(f.overlap, 0) << f.name;
    EXPECT_LE(f.overlap, 1) << f.name;
    sum += f.weight;
  }
  EXPECT_NEAR(sum / w.size(), 1.0, 1e-6);
  // The lower weight goes with the larger overlap.
  for (size_t i = 1; i < w.size(); ++i)
    if (w[i].overlap > w[0].overlap) EXPECT_LT(w[i].weight, w[0].weight);
  LabelledFeatures f = db.labelledFeatures();
  PhonemeHistogram h = phonemeHistogram(f, 0);
  ASSERT_FALSE(h.classes.empty());
  for (const auto& c : h.counts) EXPECT_NEAR(std::accumulate(c.begin(), c.end(), 0.0), 1.0, 1e-9);
  EXPECT_NE(h.text().find("sil"), std::string::npos);
}

TEST_F(ModelTest, LookupTableHoldsTheFramesOfEachViseme) {
  ModelDatabase db = ModelDatabase::open(model());
  const int level = db.statistics().visemeLevel;
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  auto cands = db.candidates(Phoneme::M);
  ASSERT_FALSE(cands.empty());
  std::set<int64_t> ids(cands.begin(), cands.end());
  int64_t expected = 0;
  for (const auto& f : db.frames()) {
    bool same = vh.classOf(level, f.phoneme) == vh.classOf(level, Phoneme::M);
    expected += same;
    EXPECT_EQ(ids.count(f.id) == 1, same) << f.sentence << " frame " << f.frame << " " << phonemeName(f.phoneme);
  }
  EXPECT_EQ(static_cast<int64_t>(cands.size()), expected);
}

TEST_F(ModelTest, DiscardUndoRedoAndHistory) {
  ModelDatabase db = ModelDatabase::open(copyModel("edit"));
  const std::string s = db.frames().front().sentence;
  const size_t before = db.candidates(Phoneme::Sil).size();
  EditResult r = db.discard(s, FrameRange{0, 9}, "laugh");
  EXPECT_EQ(r.framesChanged, 10);
  auto frames = db.frames(s);
  for (const auto& f : frames) EXPECT_EQ(f.discarded, f.frame <= 9) << f.frame;
  EXPECT_EQ(frames[3].reason, "laugh");
  EXPECT_LT(db.candidates(Phoneme::Sil).size(), before) << "discarded frames leave the lookup table";
  EXPECT_EQ(db.statistics().discarded, 10);
  db.restore(s, FrameRange{5, 9});
  EXPECT_EQ(db.statistics().discarded, 5);
  ASSERT_TRUE(db.undo());  // the restore
  EXPECT_EQ(db.statistics().discarded, 10);
  ASSERT_TRUE(db.undo());  // the discard
  EXPECT_EQ(db.statistics().discarded, 0);
  EXPECT_EQ(db.candidates(Phoneme::Sil).size(), before);
  EXPECT_FALSE(db.undo());
  ASSERT_TRUE(db.redo());
  EXPECT_EQ(db.statistics().discarded, 10);
  auto h = db.history();
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].operation, "discard");
  EXPECT_FALSE(h[0].undone);
  EXPECT_TRUE(h[1].undone);
  // A new edit drops what could be redone.
  db.discard(s, FrameRange{20, 20}, "blink");
  EXPECT_FALSE(db.redo());
  // All of it survives reopening.
  ModelDatabase again = ModelDatabase::open(db.dir());
  EXPECT_EQ(again.statistics().discarded, 11);
  EXPECT_EQ(again.history().size(), 3u);
  // An entry of an edit this version does not know (a newer tool's) is refused, not marked
  // undone with nothing done: the history stays as it was.
  const auto renamed =
      test::runCommand("sqlite3 '" + (db.dir() / "catalog.sqlite").string() +
                       "' \"UPDATE history SET operation = 'reticulate' WHERE id = (SELECT MAX(id) FROM history)\"");
  ASSERT_EQ(renamed.status, 0) << renamed.output;
  ModelDatabase newer = ModelDatabase::open(db.dir());
  try {
    newer.undo();
    ADD_FAILURE() << "an unknown edit was undone";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("reticulate"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(newer.history().back().undone);
  EXPECT_EQ(newer.statistics().discarded, 11);
}

TEST_F(ModelTest, MovingABoundaryRelabelsTheFrames) {
  ModelDatabase db = ModelDatabase::open(copyModel("move"));
  const std::string s = db.frames().front().sentence;
  auto segs = db.segments(s);
  // The first segment after silence: move its start 60 ms earlier.
  size_t i = 0;
  while (i + 1 < segs.size() && segs[i].first == "sil") ++i;
  ASSERT_GT(i, 0u);
  const double old = segs[i].second.begin.count();
  const double moved = old - 0.06;
  auto labelAt = [&](ModelDatabase& d, double t) {
    for (const auto& f : d.frames(s))
      if (f.time >= t) return std::string(phonemeName(f.phoneme));
    return std::string();
  };
  EXPECT_EQ(labelAt(db, moved + 0.001), "sil");
  db.moveBoundary(s, static_cast<int>(i - 1), Seconds(moved));
  EXPECT_EQ(labelAt(db, moved + 0.001), segs[i].first);
  EXPECT_NEAR(db.segments(s)[i].second.begin.count(), moved, 1e-9);
  EXPECT_NEAR(db.segments(s)[i - 1].second.end.count(), moved, 1e-9);
  db.undo();
  EXPECT_NEAR(db.segments(s)[i].second.begin.count(), old, 1e-9);
  EXPECT_EQ(labelAt(db, moved + 0.001), "sil");
  // Out of range: a clear error, nothing changed.
  EXPECT_THROW(db.moveBoundary(s, static_cast<int>(i - 1), Seconds(segs[i].second.end.count() + 1)), DataError);
  EXPECT_THROW(db.moveBoundary(s, 9999, Seconds(1)), DataError);
  EXPECT_THROW(db.discard("no-such-sentence", FrameRange{0, 1}, "x"), DataError);
  EXPECT_THROW(db.discard(s, FrameRange{0, 1}, ""), DataError);
  EXPECT_THROW(FrameRange::parse("9-3"), DataError);
  EXPECT_THROW(FrameRange::parse("abc"), DataError);
  EXPECT_EQ(db.history().size(), 1u);
  EXPECT_NEAR(db.segments(s)[i].second.begin.count(), old, 1e-9);
}

TEST_F(ModelTest, AReaderSeesOneStateWhileAnotherProgramCommitsEdits) {
  // The preview opens the model the closure corrector is editing: two connections to one catalog.
  const fs::path m = copyModel("snapshot");
  ModelDatabase reader = ModelDatabase::open(m);
  ModelDatabase editor = ModelDatabase::open(m);
  const std::string s = reader.frames().front().sentence;
  const auto segs = reader.segments(s);
  size_t i = 0;
  while (i + 1 < segs.size() && segs[i].first == "sil") ++i;
  ASSERT_GT(i, 0u);
  const double old = segs[i].second.begin.count(), moved = old - 0.06;
  auto labels = [&](const ModelDatabase& d) {
    std::string out;
    for (const auto& f : d.frames(s)) out += std::string(phonemeName(f.phoneme)) + " ";
    return out;
  };
  const std::string before = labels(reader);
  {
    const ModelDatabase::ReadSnapshot snapshot = reader.readSnapshot();
    editor.moveBoundary(s, static_cast<int>(i - 1), Seconds(moved));  // commits: never blocked by the reader
    EXPECT_NEAR(reader.segments(s)[i].second.begin.count(), old, 1e-9) << "the snapshot's state";
    EXPECT_EQ(labels(reader), before) << "segments and frame labels of one state";
  }
  EXPECT_NEAR(reader.segments(s)[i].second.begin.count(), moved, 1e-9) << "after the snapshot, the commit";
  EXPECT_NE(labels(reader), before);
  EXPECT_EQ(labels(reader), labels(editor));
}

TEST_F(ModelTest, AKilledBatchOfEditsLosesNothingCommitted) {
  const fs::path dir = copyModel("crash");
  const std::string s = ModelDatabase::open(dir).frames().front().sentence;
  int pipeFd[2];
  ASSERT_EQ(pipe(pipeFd), 0);
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipeFd[0]);
    ModelDatabase db = ModelDatabase::open(dir);
    for (int i = 0; i < 100000; ++i) {
      db.discard(s, FrameRange{i % 50, i % 50}, "edit " + std::to_string(i));
      char line[32];
      int n = std::snprintf(line, sizeof line, "%d\n", i);
      if (write(pipeFd[1], line, n) != n) _exit(2);
    }
    _exit(0);
  }
  close(pipeFd[1]);
  // Let it commit a few edits, then kill it in the middle of whatever it is doing.
  std::string got;
  char buf[256];
  int committed = -1;
  while (committed < 12) {
    ssize_t n = read(pipeFd[0], buf, sizeof buf);
    ASSERT_GT(n, 0) << "the editing child died";
    got.append(buf, n);
    size_t end = got.rfind('\n');
    if (end == std::string::npos) continue;
    size_t start = got.rfind('\n', end - 1);
    committed = std::stoi(got.substr(start == std::string::npos ? 0 : start + 1, end));
  }
  usleep(3000);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  close(pipeFd[0]);
  ASSERT_TRUE(WIFSIGNALED(status));
  ModelDatabase db = ModelDatabase::open(dir);
  auto h = db.history();
  ASSERT_GE(static_cast<int>(h.size()), committed + 1) << "an edit reported committed is gone";
  for (int i = 0; i <= committed; ++i)
    EXPECT_EQ(h[i].description, "discard " + s + " frames " + std::to_string(i % 50) + ": edit " + std::to_string(i));
  // Consistent: every discarded frame has its reason, the lookup table matches the discards.
  int64_t discarded = 0;
  for (const auto& f : db.frames()) {
    discarded += f.discarded;
    EXPECT_EQ(f.discarded, !f.reason.empty());
  }
  EXPECT_EQ(discarded, std::min<int64_t>(50, static_cast<int64_t>(h.size())));
  int64_t inLookup = 0;
  for (const auto& [v, n] : db.statistics().lookupSizes) inLookup += n;
  EXPECT_EQ(inLookup, db.statistics().frames - discarded);
}

TEST_F(ModelTest, TwoProgramsEditingOneModelLoseNothing) {
  // The closure corrector and thead db (or the mask editor) on one model at the same time: two
  // processes edit it in a loop, each on its own frames, each undoing its own edit now and then,
  // and tell through a pipe every edit they were told was committed.
  const fs::path dir = copyModel("two-programs");
  const std::string s = ModelDatabase::open(dir).frames().front().sentence;
  constexpr int kEdits = 60, kUndoEvery = 5, kFramesEach = 8;
  auto frameOf = [](int who, int i) { return static_cast<int64_t>(who * 20 + i % kFramesEach); };
  int fds[2][2], go[2];
  pid_t kids[2];
  ASSERT_EQ(pipe(go), 0);  // both start on one signal
  for (int who = 0; who < 2; ++who) {
    ASSERT_EQ(pipe(fds[who]), 0);
    kids[who] = fork();
    ASSERT_GE(kids[who], 0);
    if (kids[who] != 0) {
      close(fds[who][1]);
      continue;
    }
    close(fds[who][0]);
    auto say = [&](const std::string& line) {
      if (write(fds[who][1], line.data(), line.size()) != static_cast<ssize_t>(line.size())) _exit(2);
    };
    try {
      ModelDatabase db = ModelDatabase::open(dir);
      close(go[1]);
      char start = 0;
      if (read(go[0], &start, 1) != 1) _exit(4);
      for (int i = 0; i < kEdits; ++i) {
        usleep(1000);  // a person's pause between edits, or thead db's start-up
        const int64_t f = frameOf(who, i);
        const EditResult r =
            (i / kFramesEach) % 2 == 0
                ? db.discard(s, FrameRange{f, f}, "program " + std::to_string(who) + " edit " + std::to_string(i))
                : db.restore(s, FrameRange{f, f});
        say("edit " + std::to_string(r.historyId) + " " + std::to_string(i) + "\n");
        if (i % kUndoEvery == kUndoEvery - 1) {
          const auto u = db.undo();
          say("undo " + std::to_string(u ? u->historyId : -1) + " " + std::to_string(i) + "\n");
        }
      }
    } catch (const std::exception& e) {
      say(std::string("error ") + e.what() + "\n");
      _exit(3);
    }
    _exit(0);
  }
  close(go[0]);
  ASSERT_EQ(write(go[1], "gg", 2), 2);
  close(go[1]);
  // What each program said, and what its own edits leave on its frames.
  std::map<int64_t, int> editOf[2];
  std::set<int64_t> undone;
  std::map<int64_t, bool> expected;  // frame -> discarded
  for (int who = 0; who < 2; ++who) {
    std::string got;
    char buf[512];
    for (ssize_t n; (n = read(fds[who][0], buf, sizeof buf)) > 0;) got.append(buf, n);
    close(fds[who][0]);
    int status = 0;
    waitpid(kids[who], &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "program " << who << ": " << got;
    std::vector<std::pair<int64_t, bool>> stack;  // (frame, state before) of each live edit
    std::map<int64_t, bool> state;
    std::istringstream lines(got);
    for (std::string kind; lines >> kind;) {
      int64_t id = 0;
      int i = 0;
      lines >> id >> i;
      ASSERT_NE(kind, "error");
      if (kind == "edit") {
        editOf[who][id] = i;
        const int64_t f = frameOf(who, i);
        stack.push_back({f, state[f]});
        state[f] = (i / kFramesEach) % 2 == 0;
      } else {
        ASSERT_TRUE(editOf[who].count(id)) << "program " << who << " undid an edit of the other: " << id;
        undone.insert(id);
        state[stack.back().first] = stack.back().second;
        stack.pop_back();
      }
    }
    EXPECT_EQ(editOf[who].size(), static_cast<size_t>(kEdits));
    expected.insert(state.begin(), state.end());
  }
  // Every committed edit is in the history, once, as its program described it; nothing corrupt.
  ModelDatabase db = ModelDatabase::open(dir);
  EXPECT_TRUE(db.checkIntegrity().empty());
  const auto h = db.history();
  EXPECT_EQ(h.size(), static_cast<size_t>(2 * kEdits)) << "a history entry lost or doubled";
  int turns = 0;  // how often the history passes from one program's edits to the other's
  for (size_t k = 1; k < h.size(); ++k) turns += editOf[0].count(h[k].id) != editOf[0].count(h[k - 1].id);
  std::printf("two programs, %d edits each: the history changes hands %d times\n", kEdits, turns);
  for (const auto& e : h) {
    const int who = editOf[0].count(e.id) ? 0 : 1;
    ASSERT_TRUE(editOf[who].count(e.id)) << "an entry nobody reported: " << e.description;
    EXPECT_EQ(e.undone, undone.count(e.id) > 0) << e.description;
    const int i = editOf[who][e.id];
    if ((i / kFramesEach) % 2 == 0)
      EXPECT_EQ(e.description, "discard " + s + " frames " + std::to_string(frameOf(who, i)) + ": program " +
                                   std::to_string(who) + " edit " + std::to_string(i));
  }
  for (const auto& f : db.frames(s))
    if (expected.count(f.frame)) EXPECT_EQ(f.discarded, expected[f.frame]) << "frame " << f.frame;
}

TEST_F(ModelTest, AProgramIsToldWhenAnotherChangedTheModel) {
  const fs::path dir = copyModel("told");
  ModelDatabase app = ModelDatabase::open(dir), cli = ModelDatabase::open(dir);
  const std::string s = app.frames().front().sentence;
  EXPECT_FALSE(app.changedElsewhere());
  app.discard(s, FrameRange{3, 3}, "own edit");
  EXPECT_FALSE(app.changedElsewhere()) << "its own edits do not count";
  EXPECT_TRUE(cli.changedElsewhere()) << "the other program's commit";
  EXPECT_FALSE(cli.changedElsewhere()) << "told once";
  cli.discard(s, FrameRange{5, 5}, "the other's edit");
  EXPECT_TRUE(app.changedElsewhere());
  // The app's undo takes back its own edit, not the later one of the other program.
  const auto u = app.undo();
  ASSERT_TRUE(u.has_value());
  EXPECT_NE(u->description.find("own edit"), std::string::npos) << u->description;
  // A fresh program (thead db undo) undoes the model's last.
  ModelDatabase fresh = ModelDatabase::open(dir);
  const auto v = fresh.undo();
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->description.find("the other's edit"), std::string::npos) << v->description;
  // A program reading a snapshot blocks no writer.
  {
    ModelDatabase holder = ModelDatabase::open(dir);
    const auto snapshot = holder.readSnapshot();  // a reader blocks nobody
    EXPECT_NO_THROW(cli.discard(s, FrameRange{6, 6}, "while a reader reads"));
  }
}

/// What a child process said that ran on a disk as good as full.
struct FullDiskRun {
  int done = 0;      // edits it was told were committed
  std::string said;  // "ok", or the error it was told
};

/// Runs f in a child process that cannot write a file past `bytes` (RLIMIT_FSIZE: the disk as good
/// as full); f counts the edits committed in `done`.
FullDiskRun inAFullDisk(rlim_t bytes, const std::function<void(int& done)>& f) {
  int fd[2];
  if (pipe(fd) != 0) return {0, "no pipe"};
  const pid_t child = fork();
  if (child == 0) {
    close(fd[0]);
    signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails (EFBIG) instead of killing
    const rlimit lim{bytes, bytes};
    setrlimit(RLIMIT_FSIZE, &lim);
    int done = 0;
    std::string said = "ok";
    try {
      f(done);
    } catch (const Error& e) {
      said = std::string("error: ") + e.what();
    } catch (const std::exception& e) {
      said = std::string("not a thead error: ") + e.what();
    }
    said = std::to_string(done) + "|" + said;
    if (write(fd[1], said.data(), said.size()) < 0) _exit(2);
    _exit(0);
  }
  close(fd[1]);
  std::string got;
  char buf[512];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) got.append(buf, n);
  close(fd[0]);
  int status = 0;
  waitpid(child, &status, 0);
  FullDiskRun r;
  const size_t bar = got.find('|');
  if (bar == std::string::npos) return {0, got + " (the child died)"};
  r.done = std::atoi(got.substr(0, bar).c_str());
  r.said = got.substr(bar + 1);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) r.said += " (the child died)";
  return r;
}

TEST_F(ModelTest, AFullDiskDuringAnEditLeavesTheModelAsItWas) {
  // 64 KB: room for SQLite's shared-memory index and a mask image, not for the edits' pages.
  constexpr rlim_t kRoom = 64 * 1024;
  const fs::path dir = copyModel("full-disk");
  std::string s;
  size_t history = 0;
  std::optional<ModelMask> mask;
  {
    ModelDatabase db = ModelDatabase::open(dir);
    s = db.frames().front().sentence;
    history = db.history().size();
    mask = db.mask("mouth");
    ASSERT_TRUE(mask.has_value()) << "the build stores the mouth's mask";
  }
  auto files = [&] {
    std::set<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.path().filename().string().find("catalog.sqlite") == std::string::npos)
        names.insert(fs::relative(e.path(), dir).string());
    return names;
  };
  const std::set<std::string> before = files();
  const FullDiskRun discard = inAFullDisk(kRoom, [&](int& done) {
    ModelDatabase db = ModelDatabase::open(dir);
    for (int f = 2; f < 60; ++f, ++done) db.discard(s, FrameRange{f, f}, "a full disk");
  });
  const FullDiskRun masked = inAFullDisk(kRoom, [&](int& done) {
    ModelDatabase db = ModelDatabase::open(dir);
    for (int i = 0; i < 20; ++i, ++done) db.setMask("mouth", mask->contours, "a full disk");
  });
  std::printf("discard: %d edits, then %s\nmask: %d edits, then %s\n", discard.done, discard.said.c_str(), masked.done,
              masked.said.c_str());
  for (const FullDiskRun* r : {&discard, &masked}) {
    EXPECT_EQ(r->said.rfind("error: ", 0), 0u) << r->said;
    EXPECT_TRUE(r->said.find("full") != std::string::npos || r->said.find("disk") != std::string::npos) << r->said;
  }
  // The model as it was before the failed edit: sound, every committed edit there, nothing else,
  // no stray file (the failed mask's image removed).
  ModelDatabase db = ModelDatabase::open(dir);
  EXPECT_TRUE(db.checkIntegrity().empty());
  EXPECT_EQ(db.history().size(), history + discard.done + masked.done);
  for (const auto& f : db.frames(s))
    EXPECT_EQ(f.discarded, f.frame >= 2 && f.frame < 2 + discard.done) << "frame " << f.frame;
  std::set<std::string> now = files();
  int newImages = 0;
  for (auto it = now.begin(); it != now.end();)
    if (!before.count(*it) && it->rfind("masks/mouth-", 0) == 0 && it->find("partial") == std::string::npos)
      ++newImages, it = now.erase(it);
    else
      ++it;
  EXPECT_EQ(newImages, masked.done) << "one image for each committed mask";
  EXPECT_EQ(now, before);
  // And it takes edits again once there is room.
  EXPECT_NO_THROW(db.discard(s, FrameRange{0, 0}, "room again"));
}

TEST_F(ModelTest, OpeningAModelOfAnotherVersionSaysSo) {
  const fs::path dir = copyModel("newer");
  const int newer = ModelDatabase::kVersion + 1;
  auto j = nlohmann::json::parse(test::readBytes(dir / "model.json"));
  j["version"] = newer;
  test::writeBytes(dir / "model.json", j.dump());
  try {
    ModelDatabase::open(dir);
    FAIL() << "opened a model of a newer version";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("version " + std::to_string(newer)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("newer thead"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ModelDatabase::open(dir_->path() / "nothing-here"), IoError);
}

TEST_F(ModelTest, ATruncatedArchiveIsAClearError) {
  const fs::path dir = copyModel("trunc");
  fs::resize_file(dir / "parts/mouth.samples", 1000);
  ModelDatabase db = ModelDatabase::open(dir);
  try {
    db.sample("mouth", db.frames().back().id);
    FAIL() << "read past the end of a truncated archive";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("mouth.samples"), std::string::npos) << e.what();
  }
}

// A model built before the resampling was recorded reads as bilinear (and is drawn so); one that
// names a resampling this version does not know is a clear error.
TEST_F(ModelTest, AModelWithoutItsResamplingReadsAsBilinear) {
  const fs::path dir = copyModel("resampling");
  auto sql = [&](const std::string& statement) {
    const auto r = test::runCommand("sqlite3 '" + (dir / "catalog.sqlite").string() + "' \"" + statement + "\"");
    ASSERT_EQ(r.status, 0) << r.output;
  };
  sql("DELETE FROM meta WHERE key = 'resampling'");
  EXPECT_EQ(ModelDatabase::open(dir).sampleResampling(), Resampling::Linear);
  sql("INSERT INTO meta(key, value) VALUES ('resampling', 'sinc')");
  try {
    ModelDatabase::open(dir).sampleResampling();
    FAIL() << "an unknown resampling was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("sinc"), std::string::npos) << e.what();
  }
}

// The build measures each recording's light on its base face; a damaged entry is a clear error.
TEST_F(ModelTest, TheRecordingsLightIsMeasuredAndADamagedOneIsTold) {
  const fs::path dir = copyModel("light");
  {
    const ModelDatabase db = ModelDatabase::open(dir);
    const auto light = db.baseLight();
    ASSERT_FALSE(light.empty());
    for (const auto& [sentence, c] : light)
      for (int k = 0; k < 3; ++k) EXPECT_TRUE(c[k] > 0 && c[k] < 255) << sentence;
  }
  const auto r = test::runCommand("sqlite3 '" + (dir / "catalog.sqlite").string() +
                                  "' \"UPDATE meta SET value = '[1, 2]' WHERE key = 'base_light'\"");
  ASSERT_EQ(r.status, 0) << r.output;
  try {
    ModelDatabase::open(dir).baseLight();
    FAIL() << "a damaged base_light was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("base_light"), std::string::npos) << e.what();
  }
}

TEST_F(ModelTest, ResumesAnInterruptedBuildAndReportsBadSentences) {
  test::TempDir d;
  fs::copy(session(), d / "s", fs::copy_options::recursive);
  Session s = Session::open(d / "s");
  // One sentence without its analysis: reported, the others built.
  const std::string missing = s.sentences()[1].id;
  fs::remove(d / "s/analysis" / (missing + ".csv"));
  BuildModelOptions o;
  o.only = {s.sentences()[0].id, missing};
  NullProgress np;
  std::vector<std::string> failed;
  BuildModelReport r =
      buildModel({s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / "m"}, o, np,
                 [&](const BatchFailure& f) { failed.push_back(f.id); });
  EXPECT_EQ(r.built, 1);
  EXPECT_EQ(r.failed, 1);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0], missing);
  EXPECT_NE(r.failures[0].message.find("not analysed"), std::string::npos) << r.failures[0].message;
  // A build that was stopped after extracting: its extraction files are reused.
  fs::create_directories(d / "m2/.build");
  {
    BuildModelOptions one;
    one.only = {s.sentences()[0].id};
    buildModel({s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / "m3"}, one, np);
  }
  CancellableProgress cancel;
  cancel.cancel();
  BuildModelReport c = buildModel(
      {s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / "m2"}, o, cancel);
  EXPECT_TRUE(c.cancelled);
  EXPECT_FALSE(fs::exists(d / "m2/model.json"));
  // A crash while a new model and the old changed places: the next build finishes the exchange
  // (the new one was complete) or puts the old one back (it was not), then goes on.
  ASSERT_TRUE(fs::exists(d / "m3/model.json"));
  fs::copy(d / "m3", d / "m3.building", fs::copy_options::recursive);
  fs::rename(d / "m3", d / "m3.replaced");
  auto again = [&](const char* m) {
    buildModel({s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / m}, o, cancel);
  };
  again("m3");
  EXPECT_TRUE(fs::exists(d / "m3/model.json"));
  EXPECT_FALSE(fs::exists(d / "m3.replaced"));
  EXPECT_NO_THROW(ModelDatabase::open(d / "m3"));
  fs::remove_all(d / "m3.building");
  fs::rename(d / "m3", d / "m3.replaced");
  again("m3");
  EXPECT_TRUE(fs::exists(d / "m3/model.json")) << "the old model put back";
  EXPECT_FALSE(fs::exists(d / "m3.replaced"));
  // A session without ground truth cannot stand in for an analysis.
  Session empty = Session::create(d / "empty", "no truth");
  EXPECT_THROW(truthAsAnalysis(empty), DataError);
  // No usable sentence at all: an error that says what to do.
  fs::remove_all(d / "s/analysis");
  try {
    buildModel({s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / "m4"},
               BuildModelOptions{}, np);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("thead analyze"), std::string::npos) << e.what();
  }
}

TEST_F(ModelTest, TheSentencesAudioVideoOffsetMovesItsLabelsOntoTheVideo) {
  // Set in the examiner (§2.5): the video 40 ms late. The model's segments are in video time.
  test::TempDir d;
  fs::copy(session(), d / "s", fs::copy_options::recursive);
  Session s = Session::open(d / "s");
  const std::string id = s.sentences()[0].id;
  s.find(id)->avOffset = Seconds(0.04);
  s.save();
  BuildModelOptions o;
  o.only = {id};
  NullProgress np;
  buildModel({s, readCalibration(d / "s/calibration.json"), *head_, defaultMaskContours(*head_), d / "m"}, o, np);
  const auto moved = ModelDatabase::open(d / "m").segments(id);
  const auto as = ModelDatabase::open(model()).segments(id);
  ASSERT_EQ(moved.size(), as.size());
  for (size_t i = 0; i < as.size(); ++i) {
    EXPECT_NEAR(moved[i].second.begin.count(), as[i].second.begin.count() + 0.04, 1e-6) << i;
    EXPECT_NEAR(moved[i].second.end.count(), as[i].second.end.count() + 0.04, 1e-6) << i;
  }
}

TEST_F(ModelTest, StoresTheSoundOfEveryFrame) {
  // The acoustic target's material: 13 cepstra a frame, louder (c0) where the talent speaks
  // than in the silences around.
  const ModelDatabase db = ModelDatabase::open(model());
  const auto sound = db.acoustics();
  const auto frames = db.frames();
  ASSERT_EQ(sound.size(), frames.size());
  double speech = 0, silence = 0;
  int ns = 0, nq = 0;
  for (const auto& f : frames) {
    const auto& v = sound.at(f.id);
    ASSERT_EQ(v.size(), 13u);
    for (float x : v) ASSERT_TRUE(std::isfinite(x));
    if (isVowel(f.phoneme)) speech += v[0], ++ns;
    if (f.phoneme == Phoneme::Sil) silence += v[0], ++nq;
  }
  ASSERT_GT(ns, 10);
  ASSERT_GT(nq, 10);
  EXPECT_GT(speech / ns, silence / nq + 1.0);
  EXPECT_EQ(report_->withoutAcoustics, 0);

  // A model built before: addModelAcoustics computes the same from the session.
  const fs::path c = copyModel("m-no-sound");
  {
    ModelDatabase old = ModelDatabase::open(c);
    old.setAcoustics({});
    EXPECT_TRUE(old.acoustics().empty());
  }
  NullProgress np;
  const AcousticsReport r = addModelAcoustics(Session::open(session()), c, np);
  EXPECT_EQ(r.sentences, 3);
  EXPECT_TRUE(r.failures.empty());
  const auto again = ModelDatabase::open(c).acoustics();
  ASSERT_EQ(again.size(), sound.size());
  for (const auto& [id, v] : sound)
    for (size_t k = 0; k < v.size(); ++k) ASSERT_NEAR(again.at(id)[k], v[k], 1e-5f) << id;

  // A frame the model lacks is refused, and nothing changes.
  ModelDatabase edit = ModelDatabase::open(c);
  EXPECT_THROW(edit.setAcoustics({{frames.front().id, std::vector<float>(13, 1.f)}, {-7, std::vector<float>(13, 0.f)}}),
               DataError);
  EXPECT_EQ(edit.acoustics().at(frames.front().id), sound.at(frames.front().id));
}

TEST(AlphaMask, FollowsEquation2_2) {
  PartContours c;
  c.inner = {{-10, -10}, {10, -10}, {10, 10}, {-10, 10}};
  c.outer = {{-20, -20}, {20, -20}, {20, 20}, {-20, 20}};
  PartView v;
  v.width = v.height = 50;
  v.pxPerMm = 1;
  v.originMm = {-25, 25};
  cv::Mat a = alphaMask(c, v);
  auto at = [&](double x, double y) {
    glm::dvec2 p = v.toPixel({x, y});
    return a.at<float>(static_cast<int>(p.y), static_cast<int>(p.x));
  };
  EXPECT_FLOAT_EQ(at(0, 0), 1.f);
  EXPECT_FLOAT_EQ(at(9, 0), 1.f);
  EXPECT_FLOAT_EQ(at(22, 0), 0.f);
  EXPECT_NEAR(at(15, 0), 0.5, 0.06);  // halfway between the contours
  EXPECT_NEAR(at(12.5, 0), 0.75, 0.06);
  EXPECT_GT(at(11, 0), at(13, 0));
  EXPECT_GT(at(13, 0), at(18, 0));
  MaskContours m;
  m.parts["p"] = c;
  EXPECT_FALSE(m.problem());
  std::swap(m.parts["p"].inner, m.parts["p"].outer);
  EXPECT_TRUE(m.problem());
}

TEST(MaskContours, DefaultsRoundTripAndBadFilesAreErrors) {
  HeadModel h = buildGenericHead();
  MaskContours m = defaultMaskContours(h);
  EXPECT_FALSE(m.problem()) << *m.problem();
  EXPECT_TRUE(m.find("mouth") && m.find("eye-left") && m.find("eye-right"));
  test::TempDir d;
  writeMaskContours(m, d / "masks.json");
  MaskContours back = readMaskContours(d / "masks.json");
  ASSERT_EQ(back.parts.size(), m.parts.size());
  EXPECT_NEAR(back.find("mouth")->outer[3].x, m.find("mouth")->outer[3].x, 1e-3);
  // The shipped generic model's contours are these.
  MaskContours shipped = readMaskContours(test::sourceDir() / "resources/model/generic/masks.json");
  ASSERT_EQ(shipped.parts.size(), m.parts.size()) << "regenerate with: thead model generate -o resources/model/generic";
  for (const auto& [name, c] : m.parts)
    for (size_t i = 0; i < c.inner.size(); ++i) EXPECT_NEAR(shipped.find(name)->inner[i].y, c.inner[i].y, 1e-3) << name;
  test::writeBytes(d / "bad.json", "{\"format\": \"thead-mask-contours\", \"version\": 9, \"parts\": {}}");
  EXPECT_THROW(readMaskContours(d / "bad.json"), DataError);
  test::writeBytes(d / "bad2.json", "{ nope");
  EXPECT_THROW(readMaskContours(d / "bad2.json"), DataError);
}

TEST(SampleCodec, RandomAccessGivesTheSamePictureAsPlayback) {
  for (SampleCodecKind kind : {SampleCodecKind::Hevc, SampleCodecKind::H264})
    for (bool full : {true, false}) {
      SCOPED_TRACE(std::string(sampleCodecName(kind)) + (full ? " 4:4:4" : " 4:2:0"));
      SampleCodecOptions o;
      o.kind = kind;
      o.chroma444 = full;
      o.keyInterval = 5;
      SampleEncoder enc(64, 48, o);
      SampleDecoder seq(64, 48, kind), rnd(64, 48, kind);
      std::vector<std::vector<uint8_t>> packets;
      std::vector<cv::Mat> played, originals;
      for (int i = 0; i < 17; ++i) {
        cv::Mat img(48, 64, CV_8UC3);
        for (int y = 0; y < 48; ++y)
          for (int x = 0; x < 64; ++x)
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(2 * x + i), static_cast<uint8_t>(3 * y), 128);
        cv::circle(img, {10 + 2 * i, 24}, 6, cv::Scalar(20, 40, 220), -1, cv::LINE_AA);
        EncodedSample e = enc.encode(img, i == 0);
        EXPECT_EQ(e.key, i % 5 == 0) << i;
        packets.push_back(e.bytes);
        played.push_back(seq.decodeNext(e.bytes));
        originals.push_back(img);
      }
      for (int i : {0, 3, 5, 9, 16}) {
        std::vector<std::span<const uint8_t>> run;
        for (int k = i / 5 * 5; k <= i; ++k) run.emplace_back(packets[k]);
        cv::Mat r = rnd.decodeRun(run);
        EXPECT_EQ(cv::norm(r, played[i], cv::NORM_INF), 0) << i;
        EXPECT_GT(psnr(originals[i], r), 30) << i;
      }
      EXPECT_THROW(SampleEncoder(63, 48, o), DataError);
      std::vector<uint8_t> junk(40, 7);
      std::vector<std::span<const uint8_t>> bad{junk};
      EXPECT_THROW(rnd.decodeRun(bad), DataError);
    }
  SampleCodecOptions o;
  EXPECT_EQ(o.keyIntervalFor(74, 50), 30);
  EXPECT_EQ(o.keyIntervalFor(170, 112), 15);
  o.crf = 60;
  EXPECT_FALSE(o.isValid());
  EXPECT_THROW(parseSampleCodec("mpeg2"), DataError);
}

TEST(Pca, FindsTheDirectionsOfVariance) {
  // Points on a line in 4 dimensions plus small noise: one component keeps nearly all.
  std::vector<std::vector<float>> data;
  for (int i = 0; i < 200; ++i) {
    float t = static_cast<float>(i - 100);
    data.push_back({t, 2 * t + 0.01f * (i % 3), -t, 0.5f * t});
  }
  PcaBasis b = PcaBasis::fit(data, 2, 2, 0.99);
  ASSERT_EQ(b.size(), 1);
  EXPECT_GT(b.explained(1), 0.999);
  std::vector<float> c = b.project(data[150]);
  EXPECT_NEAR(std::abs(c[0]), 50.5 * std::sqrt(1 + 4 + 1 + 0.25), 0.05);  // t - mean(t) = 50.5
  EXPECT_THROW(PcaBasis::fit({{1, 2, 3, 4}}, 2, 2), DataError);
}

namespace thead::core {
namespace {

TEST(ClosureRejections, ReadBackAsWrittenAndBadFilesAreToldWithTheirName) {
  test::TempDir dir;
  EXPECT_TRUE(readClosureRejections(dir.path()).empty()) << "no file: nothing rejected";
  const std::set<ClosureKey> rejected{{"bbaf2n", 3}, {"bbaf2n", 11}, {"lgaz7s", 0}};
  writeClosureRejections(dir.path(), rejected);
  EXPECT_EQ(readClosureRejections(dir.path()), rejected);
  // What the closure corrector wrote before this reader came to core (no version) still reads.
  test::writeBytes(dir / kClosureRejectionsFile,
                   R"({"format":"thead-closure-review","rejected":[{"sentence":"a","index":2}]})");
  EXPECT_EQ(readClosureRejections(dir.path()), (std::set<ClosureKey>{{"a", 2}}));
  for (const char* bad : {"{not json", "[1,2]", R"({"format":"thead-grain","rejected":[]})",
                          R"({"format":"thead-closure-review","version":2,"rejected":[]})",
                          R"({"format":"thead-closure-review","rejected":[{"sentence":"a","index":1e60}]})",
                          R"({"format":"thead-closure-review","rejected":[{"sentence":"a","index":-1}]})",
                          R"({"format":"thead-closure-review","rejected":[{"sentence":3,"index":1}]})",
                          R"({"format":"thead-closure-review"})"}) {
    test::writeBytes(dir / kClosureRejectionsFile, bad);
    try {
      (void)readClosureRejections(dir.path());
      ADD_FAILURE() << "no error for " << bad;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("closure-review.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("delete it to start afresh"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace thead::core
