// The virtual talent: its ground truth against its pictures (landmarks on the painted features,
// the mouth opening in pixels against the rendered lips), coarticulation and motion, the two
// renderers against each other, determinism, and recording a session.
#include <cmath>
#include <set>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "TestSupport.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Session.h"
#include "thead/speech/Tts.h"
#include "thead/talent/Coarticulation.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentMotion.h"
#include "thead/talent/VirtualTalent.h"

namespace thead::core {
namespace {

constexpr double kGapTolerancePx = 1.5;  // measured lip gap vs truth
constexpr double kNoiseFree = 0.0;

VirtualTalent makeTalent(double noise = kNoiseFree, int w = 640, int h = 480) {
  TalentAppearance look;
  look.noiseSigma = noise;
  return VirtualTalent(buildGenericHead(), GenericHeadShape{}, look, CameraIntrinsics::talentDefault(w, h));
}

cv::Vec3d at(const cv::Mat& img, glm::dvec2 p) {
  cv::Vec3b v = img.at<cv::Vec3b>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x)));
  return {static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2])};
}
double luma(cv::Vec3d c) { return 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2]; }
/// Lip colour: red well above green (skin has red only moderately above green).
bool isLip(cv::Vec3d c) { return c[2] > 1.6 * c[1] && c[2] > 60; }

glm::dvec2 point(const VirtualTalent& t, const FaceFrame& f, const std::string& name) {
  const auto& n = t.pointNames();
  return f.points[std::find(n.begin(), n.end(), name) - n.begin()];
}

std::vector<FaceState> someStates() {
  std::vector<FaceState> s(4);
  s[1].head.rotationDeg = {6, -8, 3};
  s[1].mouth = {54, 4, 9, 0, 8};
  s[2].head.rotationDeg = {-5, 9, -2};
  s[2].head.shiftMm = {3, -2, 4};
  s[2].mouth = {40, 3, 5, 6, 4};
  s[3].mouth = {56, 2, 6, 0, 5};
  s[3].head.rotationDeg = {2, 4, 0};
  return s;
}

TEST(VirtualTalent, LandmarksFallOnThePaintedFeatures) {
  VirtualTalent t = makeTalent();
  auto r = makeRenderer(RendererKind::Cpu, t.camera());
  for (const FaceState& s : someStates()) {
    cv::Mat img = t.render(*r, s, 1);
    FaceFrame f = t.truth(s);
    const double skin =
        luma(at(img, (point(t, f, landmarks::kNostrilLeft) + point(t, f, landmarks::kEyeLeftInner)) * 0.5));
    // Nostrils and pupils (the globe centre is behind the pupil when the gaze is straight) are dark.
    for (const char* n :
         {landmarks::kNostrilLeft, landmarks::kNostrilRight, landmarks::kEyeLeftCentre, landmarks::kEyeRightCentre})
      EXPECT_LT(luma(at(img, point(t, f, n))), 0.5 * skin) << n;
    // The outer lip contour: skin just outside it, lip just inside (1.5 px).
    glm::dvec2 up = point(t, f, landmarks::kUpperLipOuter), down = point(t, f, landmarks::kLowerLipOuter);
    glm::dvec2 axis = glm::normalize(up - down);
    EXPECT_FALSE(isLip(at(img, up + 1.5 * axis))) << "above the upper lip";
    EXPECT_TRUE(isLip(at(img, up - 1.5 * axis))) << "in the upper lip";
    EXPECT_FALSE(isLip(at(img, down - 1.5 * axis))) << "below the lower lip";
    EXPECT_TRUE(isLip(at(img, down + 1.5 * axis))) << "in the lower lip";
    // Brow ends sit on the dark brow.
    for (const char* n : {landmarks::kBrowLeftInner, landmarks::kBrowRightOuter})
      EXPECT_LT(luma(at(img, point(t, f, n))), 0.7 * skin) << n;
  }
}

TEST(VirtualTalent, MouthOpeningInPixelsMatchesTheRenderedLips) {
  VirtualTalent t = makeTalent();
  auto r = makeRenderer(RendererKind::Cpu, t.camera());
  int checked = 0;
  for (const FaceState& s : someStates()) {
    if (s.mouth.gapMm() < 2) continue;
    cv::Mat img = t.render(*r, s, 1);
    FaceFrame f = t.truth(s);
    glm::dvec2 up = point(t, f, landmarks::kUpperLip), down = point(t, f, landmarks::kLowerLip);
    glm::dvec2 dir = glm::normalize(down - up);
    // Walk from the middle of the gap outwards until lip colour: the gap in pixels.
    glm::dvec2 mid = 0.5 * (up + down);
    auto edge = [&](glm::dvec2 d) {
      double s = 0;
      while (s < 40 && !isLip(at(img, mid + s * d))) s += 0.25;
      return s;
    };
    double measured = edge(dir) + edge(-dir);
    EXPECT_NEAR(measured, f.mouthHeightPx, kGapTolerancePx) << "mouth " << s.mouth.gapMm() << " mm";
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(VirtualTalent, TheSameStateGivesTheSamePicture) {
  VirtualTalent t = makeTalent(2.0);
  auto r = makeRenderer(RendererKind::Cpu, t.camera());
  FaceState s = someStates()[1];
  cv::Mat a = t.render(*r, s, 7), b = t.render(*r, s, 7), c = t.render(*r, s, 8);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0) << "another noise seed, other noise";
  // Camera noise of the asked size on the flat background.
  cv::Mat clean = makeTalent(0.0).render(*r, s, 7);
  cv::Mat d;
  cv::subtract(a(cv::Rect(0, 0, 80, 80)), clean(cv::Rect(0, 0, 80, 80)), d, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(d.reshape(1), mean, sd);
  EXPECT_NEAR(sd[0], 2.0, 0.3);
}

TEST(VirtualTalent, BothRenderersGiveTheSamePicture) {
  if (!openGlAvailable()) GTEST_SKIP() << "no offscreen OpenGL context here (EGL)";
  VirtualTalent t = makeTalent();
  auto cpu = makeRenderer(RendererKind::Cpu, t.camera());
  auto gl = makeRenderer(RendererKind::OpenGl, t.camera());
  for (const FaceState& s : someStates()) {
    cv::Mat a = t.render(*cpu, s, 1), b = t.render(*gl, s, 1);
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    EXPECT_LT(cv::mean(diff)[0], 1.0);
    cv::Mat big = diff.reshape(1) > 40;
    EXPECT_LT(cv::countNonZero(big), static_cast<int>(0.005 * diff.total() * 3));
  }
}

TEST(Coarticulation, ClosesForBilabialsAndOpensForOpenVowels) {
  TtsResult tts = synthesize("Bob made a happy map.");
  const Tier& phones = *tts.timeline.phones();
  std::vector<Seconds> times;
  for (double t = 0; t < tts.audio.duration().count(); t += 1.0 / 100) times.emplace_back(t);
  CoarticulationModel model;
  auto mouth = model.trajectory(phones, times);
  auto shapeAt = [&](Seconds t) {
    return mouth[std::min(times.size() - 1, static_cast<size_t>(t.count() * 100 + 0.5))];
  };
  int bilabials = 0;
  double widest = 0;
  for (const auto& iv : phones.intervals) {
    Seconds mid = (iv.range.begin + iv.range.end) / 2.0;
    if (iv.text == "m" || iv.text == "b" || iv.text == "p") {
      ++bilabials;
      EXPECT_LT(shapeAt(mid - Seconds(0.02)).gapMm(), 0.3) << iv.text << " at " << mid.count();
    }
    if (iv.text == "aa" || iv.text == "ae") widest = std::max(widest, shapeAt(mid).gapMm());
  }
  EXPECT_GE(bilabials, 5);
  EXPECT_GT(widest, 5) << "open vowels open the mouth, even between bilabials";
  // Smooth: no jump of more than 2 mm in 10 ms.
  for (size_t k = 1; k < mouth.size(); ++k) EXPECT_LT(std::abs(mouth[k].gapMm() - mouth[k - 1].gapMm()), 2.0);
}

TEST(TalentMotion, StaysInRangeBlinksAndMovesTheGaze) {
  std::vector<Seconds> times;
  for (int k = 0; k < 30 * 60; ++k) times.emplace_back(k / 30.0);  // a minute
  std::vector<Seconds> accents{Seconds(1.0), Seconds(5.0), Seconds(9.0)};
  auto a = generateMotion(times, accents, 11), b = generateMotion(times, accents, 11),
       c = generateMotion(times, accents, 12);
  int blinks = 0;
  std::set<int> gazes;
  for (size_t k = 0; k < a.size(); ++k) {
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(a[k].head.rotationDeg[i]), 10.0);
    if (k && a[k].eyeOpen == 0 && a[k - 1].eyeOpen > 0) ++blinks;
    gazes.insert(static_cast<int>(std::lround(a[k].gazeDeg.y)));
    EXPECT_EQ(a[k].head.rotationDeg, b[k].head.rotationDeg);
  }
  EXPECT_GE(blinks, 8);  // every 3.5 s on average: ~15 a minute
  EXPECT_LE(blinks, 25);
  EXPECT_GE(gazes.size(), 3u) << "camera and desk fixations";
  EXPECT_NE(a[100].head.rotationDeg, c[100].head.rotationDeg);
}

TEST(RecordTalent, WritesASessionWithTruthAndResumes) {
  test::TempDir dir;
  TalentRecordOptions o;
  o.width = 320, o.height = 240, o.seed = 5, o.jobs = 2;
  NullProgress np;
  HeadModel model = buildGenericHead();
  std::vector<std::string> sentences{"Bin blue at f two now.", "A big black bug."};
  TalentRecordReport r = recordTalentSession(dir / "s", sentences, model, o, np);
  EXPECT_EQ(r.batch.done, 2) << (r.batch.failures.empty() ? "" : r.batch.failures[0].message);
  Session s = Session::open(dir / "s");
  ASSERT_EQ(s.sentences().size(), 2u);
  EXPECT_TRUE(s.syntheticSpeech());  // the aligner labels it with the TTS voices' boundary model
  const Sentence& first = s.sentences()[0];
  EXPECT_EQ(first.transcript, sentences[0]);
  FaceTrack track = readFaceTrackCsv(s.truthCsv(first.id));
  EXPECT_EQ(static_cast<int64_t>(track.frames.size()), first.frames);
  EXPECT_EQ(track.pointNames,
            requiredLandmarks().size() == track.pointNames.size() ? track.pointNames : std::vector<std::string>{});
  EXPECT_TRUE(std::filesystem::exists(s.resolve(first.video)));
  EXPECT_TRUE(std::filesystem::exists(s.root() / "calibration.json"));
  EXPECT_EQ(readCalibration(s.root() / "calibration.json").width, 320);
  // The phoneme column follows the truth labels.
  LabelTimeline truth = readLabels(s.root() / "truth" / (first.id + ".phn"));
  std::set<std::string> seen;
  for (const auto& f : track.frames) seen.insert(f.phoneme);
  EXPECT_TRUE(seen.count("b") && seen.count("uw")) << "phonemes of 'bin blue'";
  // ffprobe reads the video with its sound.
  auto probe = test::runCommand("ffprobe -v error -show_entries stream=codec_type -of csv=p=0 '" +
                                s.resolve(first.video).string() + "'");
  EXPECT_NE(probe.output.find("video"), std::string::npos);
  EXPECT_NE(probe.output.find("audio"), std::string::npos);
  // Again: nothing redone; the same seed gives the same truth.
  TalentRecordReport again = recordTalentSession(dir / "s", sentences, model, o, np);
  EXPECT_EQ(again.batch.skipped, 2);
  TalentRecordReport other = recordTalentSession(dir / "t", sentences, model, o, np);
  EXPECT_EQ(test::readBytes(dir / "s/truth/t001.csv"), test::readBytes(dir / "t/truth/t001.csv"));
  o.seed = 6;
  recordTalentSession(dir / "u", sentences, model, o, np);
  EXPECT_NE(test::readBytes(dir / "s/truth/t001.csv"), test::readBytes(dir / "u/truth/t001.csv"));
}

TEST(RecordTalent, RefusesBadOptionsClearly) {
  test::TempDir dir;
  NullProgress np;
  HeadModel model = buildGenericHead();
  TalentRecordOptions o;
  o.fps = 24;
  EXPECT_THROW(recordTalentSession(dir / "s", {"Hello."}, model, o, np), DataError);
  o = {};
  o.width = 321;
  EXPECT_THROW(recordTalentSession(dir / "s", {"Hello."}, model, o, np), DataError);
  EXPECT_THROW(recordTalentSession(dir / "s", {}, model, TalentRecordOptions{}, np), DataError);
  EXPECT_FALSE(std::filesystem::exists(dir / "s")) << "nothing written for refused options";
  // Another text for an existing sentence id: refused, the session left as it was.
  o = {};
  o.width = 160, o.height = 120;
  recordTalentSession(dir / "s", {"Hello."}, model, o, np);
  std::string before = test::readBytes(dir / "s/session.json");
  EXPECT_THROW(recordTalentSession(dir / "s", {"Goodbye."}, model, o, np), DataError);
  EXPECT_EQ(test::readBytes(dir / "s/session.json"), before);
}

TEST(FaceTrack, CsvRoundTripsAndBadFilesNameTheLine) {
  test::TempDir dir;
  FaceTrack t;
  t.pointNames = {"a", "b"};
  FaceFrame f;
  f.frame = 3;
  f.pose.rotationDeg = {1.5, -2, 0.25};
  f.mouthHeightPx = 7.125;
  f.phoneme = "aa";
  f.points = {{1, 2}, {3.5, 4.25}};
  FaceFrame lost = f;
  lost.points[0] = {std::nan(""), std::nan("")};
  t.frames = {f, lost};
  writeFaceTrackCsv(t, dir / "x.csv");
  FaceTrack back = readFaceTrackCsv(dir / "x.csv");
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_TRUE(std::isnan(back.frames[1].points[0].x)) << "a lost point reads back as not measured";
  EXPECT_EQ(back.pointNames, t.pointNames);
  EXPECT_EQ(back.frames[0].phoneme, "aa");
  EXPECT_DOUBLE_EQ(back.frames[0].points[1].y, 4.25);
  EXPECT_DOUBLE_EQ(back.frames[0].mouthHeightPx, 7.125);
  std::string text = test::readBytes(dir / "x.csv");
  test::writeBytes(dir / "bad.csv", text + "4,0.1,1\n");
  try {
    readFaceTrackCsv(dir / "bad.csv");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(":4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace thead::core
