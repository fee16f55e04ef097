// The player (thesis §2.3.3, §3.4, §3.5.2): parts drawn back onto a face, the renderers, head
// motion, blinks, and whole syntheses checked on the video a player would show: its duration
// (ffprobe), its closures (measured by the image analysis on the output), its seams.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sys/file.h>
#include <unistd.h>

#include "PlayerFixture.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/BuildModel.h"
#include "thead/database/ClosureReview.h"
#include "thead/geometry/Camera.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoReader.h"
#include "thead/model/GenericHead.h"
#include "thead/model/MaskContours.h"
#include "thead/pipeline/FinalVideoCheck.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/MotionExtraction.h"
#include "thead/player/Preview.h"
#include "thead/player/Synthesize.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;
using test::Fixture;
using test::fixture;

namespace {

// Tolerances.
constexpr double kOverlayGreyLevels = 2.5;  // mean |difference| of a sample drawn back where it was cut
constexpr double kReconstructionPsnr = 30;  // a model frame re-rendered from its own samples, dB
constexpr double kSeamExcess = 1.5;         // mean gradient across the mask border, output over the base frame's
constexpr double kProbability = 0.04;       // drawn motion frequencies against the thesis's
constexpr double kClosedFraction = 0.3;  // a closure's smallest lip gap, as a share of the sentence's median open gap

double meanAbsDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::Scalar m = cv::mean(d, mask);
  return (m[0] + m[1] + m[2]) / 3;
}

double psnrIn(const cv::Mat& a, const cv::Mat& b, const cv::Rect& r) {
  cv::Mat d;
  cv::absdiff(a(r), b(r), d);
  d.convertTo(d, CV_32F);
  d = d.mul(d);
  cv::Scalar s = cv::mean(d);
  const double mse = (s[0] + s[1] + s[2]) / 3;
  return 10 * std::log10(255.0 * 255.0 / std::max(1e-6, mse));
}

/// Mean gradient magnitude (grey, Sobel) over the pixels where the mouth mask is soft.
double borderGradient(const cv::Mat& img, const cv::Mat& band) {
  cv::Mat g, gx, gy, mag;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(g, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, mag);
  return cv::mean(mag, band)[0];
}

/// The frame pixels that the mouth mask covers softly (0.1 < alpha < 0.9) under a pose.
cv::Mat softBand(const TalkingHead& th, const Pose& pose) {
  const PartOverlay& o = *th.overlay(parts::kMouth);
  cv::Mat white(o.view().height, o.view().width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat img(th.camera().height, th.camera().width, CV_8UC3, cv::Scalar(0, 0, 0));
  o.draw(img, white, pose, th.camera(), {false});
  cv::Mat g;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  return (g > 25) & (g < 230);
}

}  // namespace

TEST(PartOverlay, DrawsASampleBackWhereItWasCut) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  const ModelFrame& mf = th.frames()[40];
  auto reader = VideoReader::open(f.session / "video" / (mf.sentence + ".mp4"));
  const cv::Mat frame = reader->frame(mf.frame);
  const PartOverlay& o = *th.overlay(parts::kMouth);
  const cv::Mat sample = o.normalizer().normalize(frame, mf.pose, th.camera());
  // Drawn onto grey with the mask, the opaque inside must be the frame again.
  cv::Mat grey(frame.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  o.draw(grey, sample, mf.pose, th.camera(), {false});
  cv::Mat full(o.view().height, o.view().width, CV_8UC3, cv::Scalar(255, 255, 255)),
      probe(frame.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  o.draw(probe, full, mf.pose, th.camera(), {false});
  cv::Mat inside;
  cv::cvtColor(probe, inside, cv::COLOR_BGR2GRAY);
  cv::erode(inside >= 254, inside, cv::Mat(), {-1, -1}, 2);
  ASSERT_GT(cv::countNonZero(inside), 2000);
  EXPECT_LT(meanAbsDiff(grey, frame, inside), kOverlayGreyLevels);
  // The BGRA texture carries the mask.
  cv::Mat bgra = o.withAlpha(sample);
  EXPECT_EQ(bgra.channels(), 4);
}

TEST(PartOverlay, ACropFeathersIntoTheFrameButNotAlongTheFramesOwnEdges) {
  // A white crop in the bottom-left corner of a black frame: its top and right sides blend into
  // the frame; its left and bottom sides are the frame's edges, nothing to blend into.
  cv::Mat frame(80, 100, CV_8UC3, cv::Scalar(0, 0, 0)), crop(30, 40, CV_8UC3, cv::Scalar(255, 255, 255));
  pasteFeathered(frame, crop, {0, 50}, 4);
  auto at = [&](int x, int y) { return static_cast<int>(frame.at<cv::Vec3b>(y, x)[0]); };
  EXPECT_EQ(at(0, 79), 255);   // the frame's corner
  EXPECT_EQ(at(0, 65), 255);   // along the left edge
  EXPECT_EQ(at(20, 79), 255);  // along the bottom edge
  EXPECT_LT(at(20, 50), 100);  // the crop's top side, inside the frame: feathered
  EXPECT_LT(at(39, 65), 100);  // its right side
  EXPECT_EQ(at(20, 65), 255);  // inside
  EXPECT_EQ(at(60, 65), 0);    // beyond it
}

TEST(HeadRenderer, AModelFrameRenderedFromItsOwnSamplesIsTheRecordedFrame) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  auto r25 = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD);
  const ModelFrame& mf = th.frames()[60];
  PlayerFrame p;
  p.mouth = p.eyes = p.base = mf.id;
  const cv::Mat out = r25->render(p);
  auto reader = VideoReader::open(f.session / "video" / (mf.sentence + ".mp4"));
  const cv::Mat frame = reader->frame(mf.frame);
  ASSERT_EQ(out.size(), frame.size());
  const glm::dvec2 nose = th.camera().project(mf.pose.toCamera(th.head().landmarkPosition(landmarks::kNostrilLeft)));
  const cv::Rect face(static_cast<int>(nose.x) - 100, static_cast<int>(nose.y) - 120, 200, 240);
  const double psnr = psnrIn(out, frame, face & cv::Rect(0, 0, frame.cols, frame.rows));
  std::printf("2.5D: a model frame from its own samples: %.1f dB against the recording over the face\n", psnr);
  EXPECT_GT(psnr, kReconstructionPsnr);
  // The 3D renderer at the rest pose puts the face where the recording has it, within a few pixels.
  auto r3 = makeHeadRenderer(th, HeadRendererKind::ThreeD, RendererKind::Cpu);
  PlayerFrame q;
  q.mouth = q.eyes = th.textureFrame();
  const cv::Mat out3 = r3->render(q);
  const glm::dvec2 n3 =
      th.camera().project(r3->lastPose().toCamera(th.head().landmarkPosition(landmarks::kNostrilLeft)));
  const glm::dvec2 nr =
      th.camera().project(th.restPose().toCamera(th.head().landmarkPosition(landmarks::kNostrilLeft)));
  EXPECT_LT(glm::length(n3 - nr), 0.5);
  // A nod moves the face: the chin goes down.
  q.head.rotationDeg = {6, 0, 0};
  r3->render(q);
  const glm::dvec2 chinNod =
      th.camera().project(r3->lastPose().toCamera(th.head().landmarkPosition(landmarks::kLowerLipOuter)));
  const glm::dvec2 chinRest =
      th.camera().project(th.restPose().toCamera(th.head().landmarkPosition(landmarks::kLowerLipOuter)));
  EXPECT_GT(chinNod.y - chinRest.y, 2.0) << "pixels down";
  cv::imwrite((f.dir / "rest-3d.png").string(), out3);
}

TEST(HeadRenderer, TheMaskBlendsWithoutASeam) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  auto r = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD);
  const auto& frames = th.frames();
  // A base frame with a mouth from another sentence.
  const ModelFrame& base = frames[30];
  const ModelFrame* other = nullptr;
  for (const auto& mf : frames)
    if (mf.sentence != base.sentence && std::isfinite(mf.openingMm) && mf.openingMm > 3) other = &mf;
  ASSERT_TRUE(other);
  PlayerFrame p;
  p.base = base.id, p.mouth = other->id;
  const cv::Mat out = r->render(p);
  PlayerFrame own;
  own.base = own.mouth = base.id;
  const cv::Mat ref = r->render(own);
  const cv::Mat band = softBand(th, base.pose);
  ASSERT_GT(cv::countNonZero(band), 200);
  const double g = borderGradient(out, band), g0 = borderGradient(ref, band);
  std::printf("gradient across the mouth mask's soft border: %.1f (the base frame's own mouth: %.1f)\n", g, g0);
  EXPECT_LT(g, kSeamExcess * g0 + 2);
  // A sample recorded under other light (red +30%): matched, still no seam; unmatched, the
  // measure sees it.
  const PartOverlay& o = *th.overlay(parts::kMouth);
  cv::Mat sample = th.database().sample(parts::kMouth, other->id).value();
  cv::Mat tinted;
  cv::multiply(sample, cv::Scalar(1.0, 1.0, 1.3), tinted);
  cv::Mat withBase = ref.clone(), matched = ref.clone();
  o.draw(withBase, tinted, base.pose, th.camera(), {false});
  o.draw(matched, tinted, base.pose, th.camera(), {});
  auto redStep = [&](const cv::Mat& img) {
    cv::Mat ch[3];
    cv::split(img, ch);
    cv::Mat gx, gy, mag;
    cv::Sobel(ch[2], gx, CV_32F, 1, 0);
    cv::Sobel(ch[2], gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, mag);
    return cv::mean(mag, band)[0];
  };
  std::printf("red gradient across the border, tinted sample: %.1f unmatched, %.1f matched, %.1f own\n",
              redStep(withBase), redStep(matched), redStep(ref));
  EXPECT_LT(redStep(matched), redStep(withBase));
  EXPECT_LT(redStep(matched), kSeamExcess * redStep(ref) + 2);
}

// Base frames (§3.4.4): each seed plays another recording (its light and head motion), a
// leave-one-out never shows the left-out recording, and a video longer than any recording joins
// where the head's pose is close. Every output of one recording's length used to take the same
// longest stretch: a recording is one frame period "shorter" than its own length.
// The build measures each recording's light; base frames are drawn from the recordings whose
// light is nearest the session's usual one, never from those under an odd cast.
TEST(BaseFrames, ComeFromRecordingsUnderTheUsualLight) {
  Fixture& f = fixture();
  std::set<std::string> recordings;  // those with kept frames (the expression's are kept out)
  for (const auto& fr : f.th->frames()) recordings.insert(fr.sentence);
  ASSERT_EQ(f.th->baseLight().size(), recordings.size()) << "the build measures every recording's light";
  const fs::path copy = f.dir / "light-model";
  fs::copy(f.model, copy, fs::copy_options::recursive);
  // A third of the recordings under a blue cast (B - G up by 40 levels), the others as measured.
  std::set<std::string> blue;
  nlohmann::json light = nlohmann::json::object();
  int k = 0;
  for (const auto& [sentence, c] : f.th->baseLight()) {
    const bool cast = k++ % 3 == 0;
    if (cast) blue.insert(sentence);
    light[sentence] = {c[0] + (cast ? 40 : 0), c[1], c[2]};
  }
  const fs::path sql = f.dir / "light.sql";
  std::ofstream(sql) << "UPDATE meta SET value = '" << light.dump() << "' WHERE key = 'base_light';\n";
  const auto r = test::runCommand("sqlite3 '" + (copy / "catalog.sqlite").string() + "' < '" + sql.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const TalkingHead th = TalkingHead::open(copy, f.head);
  std::set<std::string> used;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    const std::string s = th.frame(chooseBaseFrames(th, 30, 30, seed).front()).sentence;
    EXPECT_EQ(blue.count(s), 0u) << s << " is under the blue cast (seed " << seed << ")";
    used.insert(s);
  }
  EXPECT_GE(used.size(), 3u) << "still several recordings";
}

TEST(BaseFrames, EachSeedAnotherRecordingNoneFromTheLeftOutAndJoinsWhereThePoseIsClose) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  std::map<std::string, std::vector<const ModelFrame*>> bySentence;
  for (const auto& fr : th.frames()) bySentence[fr.sentence].push_back(&fr);
  // The shortest sentence's own length at its own rate.
  const auto shortest = std::min_element(bySentence.begin(), bySentence.end(), [](const auto& a, const auto& b) {
    return a.second.size() < b.second.size();
  });
  const double fps = 30;
  const int n = static_cast<int>(std::lround((shortest->second.back()->time + 1.0 / 30) * fps));
  std::set<std::string> used;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const std::vector<int64_t> ids = chooseBaseFrames(th, n, fps, seed, shortest->first);
    ASSERT_EQ(ids.size(), static_cast<size_t>(n));
    const std::string sentence = th.frame(ids.front()).sentence;
    EXPECT_NE(sentence, shortest->first) << "the left-out recording";
    for (int64_t id : ids) EXPECT_EQ(th.frame(id).sentence, sentence) << "one recording covers it: no cut";
    used.insert(sentence);
  }
  EXPECT_GE(used.size(), 5u) << "seeds 1-20 over 12 recordings";

  // Longer than any recording: joins. The pose step at each join against a cut anywhere.
  double meanCut = 0;
  int cuts = 0;
  for (const auto& a : bySentence)
    for (const auto& b : bySentence)
      if (a.first < b.first) {
        meanCut += glm::length(a.second.back()->pose.rotationDeg - b.second[b.second.size() / 2]->pose.rotationDeg);
        ++cuts;
      }
  meanCut /= cuts;
  const std::vector<int64_t> ids = chooseBaseFrames(th, 30 * 40, fps, 3);
  int joins = 0;
  for (size_t i = 1; i < ids.size(); ++i) {
    const ModelFrame &a = th.frame(ids[i - 1]), &b = th.frame(ids[i]);
    if (a.sentence == b.sentence && b.frame >= a.frame && b.frame <= a.frame + 2) continue;
    ++joins;
    EXPECT_LT(glm::length(a.pose.rotationDeg - b.pose.rotationDeg), 0.5 * meanCut) << "join at output frame " << i;
  }
  EXPECT_GT(joins, 2);
}

TEST(Synthesis, TheVideoLastsAsLongAsTheSoundAndClosesAtEveryBilabial) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  SynthesisOptions o;
  const std::string text = "Bob made a map of my old farm, by the pond.";
  NullProgress np;
  const fs::path mp4 = f.dir / "bob.mp4";
  SynthesisReport rep = synthesizeVideo(th, SpeechInput::fromText(text), o, mp4, np);
  std::printf("%s\n", rep.summary().c_str());
  ASSERT_TRUE(fs::exists(mp4));
  if (test::runCommand("command -v ffprobe").status != 0) GTEST_SKIP() << "no ffprobe";
  auto probe = [&](const std::string& stream) {
    return std::stod(test::runCommand("ffprobe -v error -select_streams " + stream +
                                      " -show_entries stream=duration -of csv=p=0 '" + mp4.string() + "'")
                         .output);
  };
  const double video = probe("v:0"), audio = probe("a:0");
  EXPECT_NEAR(video, rep.duration.count(), 1.0 / 30 + 1e-3);
  EXPECT_NEAR(audio, rep.duration.count(), 1.0 / 30 + 1e-3);
  const std::string frames =
      test::runCommand(
          "ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=nb_read_frames -of csv=p=0 '" +
          mp4.string() + "'")
          .output;
  EXPECT_EQ(std::stoll(frames), rep.frames);
  EXPECT_EQ(rep.missedClosures, 0);

  // The closures seen in the output: the analysis measures the lip gap of every rendered frame.
  Session s = Session::open(f.session);
  AnalysisTraining tr = trainingFromTruth(s, 4);
  tr.sampleRegions(s);
  const FaceModel model = FaceModel::train(tr, f.head.landmarkPositions(poseFeatures()));
  const AnimationPlan plan = planAnimation(th, SpeechInput::fromText(text), o);
  auto reader = VideoReader::open(mp4);
  std::vector<double> gap;
  FaceFrame prev;
  for (int64_t i = 0; i < reader->frameCount(); ++i) {
    FaceFrame ff = analyzeFrame(reader->frame(i), model, th.camera(), prev.found ? &prev : nullptr);
    if (ff.found) prev = ff;
    gap.push_back(ff.found ? ff.mouthHeightPx : NAN);
  }
  std::vector<double> open;
  for (double g : gap)
    if (std::isfinite(g) && g > 2) open.push_back(g);
  ASSERT_GT(open.size(), 10u) << "the analysis finds the face in the output";
  std::nth_element(open.begin(), open.begin() + open.size() / 2, open.end());
  const double median = open[open.size() / 2];
  ASSERT_GE(plan.closures.size(), 5u);
  int closed = 0;
  for (auto [a, b] : plan.closures) {
    double least = 1e9;
    for (int k = std::max(0, a - 1); k <= std::min<int>(static_cast<int>(gap.size()) - 1, b + 1); ++k)
      if (std::isfinite(gap[k])) least = std::min(least, gap[k]);
    std::printf("closure frames %d-%d: smallest lip gap %.1f px (median open %.1f)\n", a, b, least, median);
    closed += least <= kClosedFraction * median;
  }
  EXPECT_EQ(closed, static_cast<int>(plan.closures.size()));
}

TEST(Synthesis, ARecordingOfTheTalentLeadsTheMouthByItsSound) {
  // One of the talent's own sentences, left out of the search, spoken again from its recording
  // and labels: the acoustic target follows its sound. TTS speech never does.
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  ASSERT_TRUE(th.selection().hasAcoustics());
  const Session s = Session::open(f.session);
  const Sentence& one = s.sentences().front();
  SpeechInput in;
  in.audio = s.resolve(one.audio.empty() ? one.video : one.audio);
  in.labels = readLabels(s.resolve(one.labels));
  SynthesisOptions o;
  o.excludeSentence = one.id;
  const AnimationPlan heard = planAnimation(th, in, o);
  EXPECT_TRUE(heard.acousticTarget);
  EXPECT_TRUE(heard.selection.missedClosures.empty());
  o.selection.acousticNeighbours = 0;
  EXPECT_FALSE(planAnimation(th, in, o).acousticTarget);
  EXPECT_FALSE(planAnimation(th, SpeechInput::fromText("Hello there."), SynthesisOptions{}).acousticTarget);
}

TEST(Synthesis, PngFramesWithTheSoundAndBadInputSaysWhatToFix) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  SynthesisOptions o;
  o.renderer = HeadRendererKind::ThreeD;
  o.backend = RendererKind::Cpu;
  NullProgress np;
  const fs::path dir = f.dir / "png";
  SynthesisReport rep = synthesizeVideo(th, SpeechInput::fromText("Hello there."), o, dir, np);
  EXPECT_TRUE(fs::exists(dir / "speech.wav"));
  EXPECT_TRUE(fs::exists(dir / "frame00000.png"));
  EXPECT_EQ(static_cast<int64_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator())), rep.frames + 1);
  // Bad input: clear errors, nothing written.
  EXPECT_THROW(planAnimation(th, SpeechInput{}, o), DataError);
  EXPECT_THROW(planAnimation(th, SpeechInput::fromRecording(f.dir / "none.wav", "hello"), o), IoError);
  SynthesisOptions bad = o;
  bad.fps = 0;
  EXPECT_THROW(planAnimation(th, SpeechInput::fromText("hi"), bad), DataError);
  bad = o;
  bad.excludeSentence = "nope";
  EXPECT_THROW(planAnimation(th, SpeechInput::fromText("hi"), bad), DataError);
  writeTextFile(f.dir / "bad-motions.json",
                "{\"format\": \"thead-motion-library\", \"version\": 1, \"motions\": [{\"kind\": \"wobble\"}]}");
  bad = o;
  bad.motionLibrary = f.dir / "bad-motions.json";
  try {
    planAnimation(th, SpeechInput::fromText("hi"), bad);
    ADD_FAILURE() << "a bad motion library is an error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad-motions.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(f.dir / "never.mp4"));
  EXPECT_THROW(synthesizeVideo(th, SpeechInput{}, o, f.dir / "never.mp4", np), DataError);
  EXPECT_FALSE(fs::exists(f.dir / "never.mp4"));
}

TEST(VisualProsody, AccentsDrawTheThesisMotionsWithItsProbabilities) {
  std::vector<Seconds> accents;
  for (int i = 0; i < 2000; ++i) accents.push_back(Seconds(1.0 + 1.5 * i));
  const MotionLibrary lib = MotionLibrary::builtIn();
  HeadMotionPlan p = planHeadMotion(static_cast<int>(30 * 3002), 30, accents, {}, lib, 5);
  std::map<std::string, int> n;
  for (const auto& e : p.events) ++n[e.what];
  EXPECT_NEAR(n["nod"] / 2000.0, 0.42, kProbability);
  EXPECT_NEAR(n["nod+overshoot"] / 2000.0, 0.18, kProbability);
  EXPECT_NEAR(n["sideways"] / 2000.0, 0.2, kProbability);
  EXPECT_NEAR(n["none"] / 2000.0, 0.2, kProbability);
  for (const auto& f : p.frames)
    for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(f.rotationDeg[k]), 10.0);
  // Every library motion enters and leaves at the frontal pose and is of the kind it says.
  for (const auto& m : lib.motions) {
    EXPECT_EQ(m.rotationDeg.front(), glm::dvec3(0.0));
    EXPECT_EQ(m.rotationDeg.back(), glm::dvec3(0.0));
    EXPECT_EQ(classifyMotion(m.rotationDeg), m.kind) << prosodicMotionName(m.kind);
  }
  // Reactive nods after closures, and the same seed gives the same motion.
  HeadMotionPlan a = planHeadMotion(90, 30, {Seconds(1.0)}, {Seconds(2.0)}, lib, 9),
                 b = planHeadMotion(90, 30, {Seconds(1.0)}, {Seconds(2.0)}, lib, 9);
  EXPECT_EQ(a.frames.size(), 90u);
  for (size_t i = 0; i < a.frames.size(); ++i) EXPECT_EQ(a.frames[i].rotationDeg, b.frames[i].rotationDeg);
  EXPECT_EQ(a.events.back().what, "reactive nod");
  // The library survives its file.
  test::TempDir dir;
  lib.write(dir / "m.json");
  MotionLibrary back = MotionLibrary::read(dir / "m.json");
  ASSERT_EQ(back.motions.size(), lib.motions.size());
  EXPECT_EQ(back.motions[2].kind, lib.motions[2].kind);
}

TEST(VisualProsody, ARecordedMotionIsNormalizedToTheFrontalPose) {
  // A recorded nod around frame 30 at 30 fps, on a head that never quite comes back to zero.
  std::vector<glm::dvec3> rec;
  for (int i = 0; i < 60; ++i) {
    const double x = (i - 20) / 20.0;
    const double nod = x > 0 && x < 1 ? -3.0 * std::sin(3.14159265 * x) : 0.0;
    rec.emplace_back(0.4 + nod, 0.2, 0.0);
  }
  auto m = normalizeMotion(rec, 30, 30, 20);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->kind, ProsodicMotion::Nod);
  EXPECT_EQ(m->rotationDeg.front(), glm::dvec3(0.0));
  EXPECT_EQ(m->rotationDeg.back(), glm::dvec3(0.0));
  EXPECT_NEAR(m->rotationDeg[m->accentFrame].x, rec[30].x, 1e-9) << "the accent frame is the recorded one";
  // Flat: no motion to learn.
  EXPECT_FALSE(normalizeMotion(std::vector<glm::dvec3>(60, glm::dvec3(0.1, 0, 0)), 30, 30, 20));
}

TEST(Blinks, TheStateMachineBlinksAsOftenAsAskedThroughTheRecordedEyes) {
  const double fps = 30;
  std::vector<EyeFrame> seq = blinkSequence(static_cast<int>(600 * fps), fps, 3);
  int blinks = 0;
  for (size_t i = 1; i < seq.size(); ++i) {
    if (seq[i].state == EyeState::Closing && seq[i - 1].state != EyeState::Closing) ++blinks;
    // Phases follow the machine of Fig. 3.20.
    if (seq[i].state != seq[i - 1].state) {
      const auto a = seq[i - 1].state, b = seq[i].state;
      const bool ok = (a == EyeState::Open && b == EyeState::Closing) ||
                      (a == EyeState::Closing && b == EyeState::Closed) ||
                      (a == EyeState::Closed && b == EyeState::Opening) ||
                      (a == EyeState::Opening && (b == EyeState::Open || b == EyeState::Closing));
      ASSERT_TRUE(ok) << i;
    }
  }
  const double interval = 600.0 / blinks;
  std::printf("blinks: %d in 600 s, one every %.2f s\n", blinks, interval);
  EXPECT_NEAR(interval, BlinkOptions{}.meanIntervalSeconds, 0.6);
  // Through the model's eye samples: closed states get the smallest lid gaps.
  Fixture& f = fixture();
  EyeSamples eyes(f.th->frames());
  EXPECT_GT(eyes.openRuns(), 3u);
  EXPECT_GT(eyes.blinks(), 0u) << "the talent blinked while recording";
  std::vector<EyeFrame> some(seq.begin(), seq.begin() + 30 * 20);
  const std::vector<int64_t> ids = eyes.choose(some, fps, 3);
  double openSum = 0, closedSum = 0;
  int openN = 0, closedN = 0;
  for (size_t i = 0; i < some.size(); ++i) {
    const double h = f.th->frame(ids[i]).eyeHeightMm;
    if (some[i].state == EyeState::Open) openSum += h, ++openN;
    if (some[i].state == EyeState::Closed) closedSum += h, ++closedN;
  }
  ASSERT_GT(closedN, 0);
  EXPECT_LT(closedSum / closedN, eyes.closedMm() + 0.3 * (eyes.openMm() - eyes.closedMm()));
  EXPECT_GT(openSum / openN, eyes.closedMm() + 0.7 * (eyes.openMm() - eyes.closedMm()));
}

TEST(VisualProsody, TheTalentsOwnNodsAreFoundAtItsAccents) {
  // The virtual talent nods at each pitch accent the TTS predicted for it; extracted from its
  // recorded poses, the library holds nods, larger at accents than at random times.
  Fixture& f = fixture();
  NullProgress np;
  MotionExtractionReport rep;
  MotionLibrary lib = extractMotionLibrary(f.th->database(), MotionExtractionOptions{}, np, &rep);
  std::printf("%s\n", rep.summary().c_str());
  ASSERT_GT(rep.placed, 10);
  EXPECT_GE(rep.placed, rep.accents * 9 / 10) << "the TTS's accents land on the recording's phones";
  const int nods = rep.kinds["nod"] + rep.kinds["nod+overshoot"];
  EXPECT_GT(nods, rep.placed / 2);
  EXPECT_GT(rep.accentPeakDeg, rep.controlPeakDeg);
  for (const auto& m : lib.motions) {
    EXPECT_EQ(m.rotationDeg.front(), glm::dvec3(0.0));
    EXPECT_EQ(m.rotationDeg.back(), glm::dvec3(0.0));
    EXPECT_NE(m.source.find('@'), std::string::npos);
  }
  // synth takes the model's library when it has one.
  lib.write(f.dir / "motions.json");
  SynthesisOptions o;
  o.motionLibrary = f.dir / "motions.json";
  const AnimationPlan plan = planAnimation(*f.th, SpeechInput::fromText("Show me the big red boat."), o);
  EXPECT_EQ(plan.motionLibrary, (f.dir / "motions.json").string());
}

TEST(HeadRenderer, TheGlobesFollowTheGazeAndTheLidsCoverThemInABlink) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  auto r = makeHeadRenderer(th, HeadRendererKind::ThreeD, RendererKind::Cpu);
  // The eye region around the left globe, at the rest pose.
  const glm::dvec2 g =
      th.camera().project(th.restPose().toCamera(th.head().landmarkPosition(landmarks::kEyeLeftCentre)));
  const cv::Rect eye(static_cast<int>(g.x) - 25, static_cast<int>(g.y) - 15, 50, 30);
  // The horizontal shift (px) that best maps the eye band of `a` onto that of `b`.
  auto shiftOf = [&](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat ga, gb;
    cv::cvtColor(a(eye), ga, cv::COLOR_BGR2GRAY);
    cv::cvtColor(b(eye), gb, cv::COLOR_BGR2GRAY);
    int best = 0;
    double bestSad = 1e300;
    for (int sft = -8; sft <= 8; ++sft) {
      double sad = 0;
      for (int y = eye.height / 2 - 4; y <= eye.height / 2 + 4; ++y)
        for (int x = 10; x < eye.width - 10; ++x) sad += std::abs(ga.at<uint8_t>(y, x) - gb.at<uint8_t>(y, x + sft));
      if (sad < bestSad) bestSad = sad, best = sft;
    }
    return best;
  };
  PlayerFrame p;
  p.mouth = th.textureFrame();
  // Open eyes: the most open recorded frame; closed: the least.
  int64_t open = -1, closed = -1;
  for (const auto& mf : th.frames()) {
    if (!std::isfinite(mf.eyeHeightMm)) continue;
    if (open < 0 || mf.eyeHeightMm > th.frame(open).eyeHeightMm) open = mf.id;
    if (closed < 0 || mf.eyeHeightMm < th.frame(closed).eyeHeightMm) closed = mf.id;
  }
  p.eyes = open;
  const cv::Mat ahead = r->render(p);
  p.gazeDeg = {15, 0};
  const cv::Mat left = r->render(p);  // towards the talent's left: the viewer's right
  p.gazeDeg = {-15, 0};
  const cv::Mat right = r->render(p);
  const int sl = shiftOf(ahead, left), sr = shiftOf(ahead, right);
  std::printf("eye band shifted %d px turned 15 degrees to the talent's left, %d px to the right\n", sl, sr);
  EXPECT_GE(sl, 2) << "the viewer's right";
  EXPECT_LE(sr, -2);
  // Lids closed: the globes are hidden, the gaze changes nothing there.
  p.eyes = closed;
  p.gazeDeg = {0, 0};
  const cv::Mat shut0 = r->render(p);
  p.gazeDeg = {15, 0};
  const cv::Mat shut1 = r->render(p);
  cv::Mat all(eye.size(), CV_8U, cv::Scalar(255));
  EXPECT_LT(meanAbsDiff(shut0(eye), shut1(eye), all), 0.25 * meanAbsDiff(ahead(eye), left(eye), all));
  cv::imwrite((f.dir / "gaze.png").string(), left);
  if (const char* d = std::getenv("THEAD_TEST_PICTURES")) {
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{ahead(eye), left(eye), right(eye), shut0(eye), shut1(eye)}, row);
    cv::resize(row, row, {}, 4, 4, cv::INTER_NEAREST);
    cv::imwrite((fs::path(d) / "gaze.png").string(), row);
  }
  // The gaze model: mostly on the interlocutor, sometimes on the desk, moving in saccades.
  const std::vector<glm::dvec2> gz = gazeSequence(30 * 120, 30, 4);
  int desk = 0;
  for (const auto& v : gz) desk += glm::length(v - GazeOptions{}.deskDeg) < 4;
  std::printf("gaze on the desk point %.0f%% of the time\n", 100.0 * desk / gz.size());
  EXPECT_GT(desk, 0);
  EXPECT_LT(desk, static_cast<int>(gz.size() / 3));
}

TEST(Synthesis, AnExpressionMarkerPlaysTheRecordedSmileInASilence) {
  Fixture& f = fixture();
  const TalkingHead& th = *f.th;
  ASSERT_EQ(th.expressions().size(), 1u) << "the smile sentence became an expression segment";
  EXPECT_EQ(th.expressions()[0].segment.name, "smile_1");
  for (const auto& mf : th.frames())
    ASSERT_NE(mf.sentence, th.expressions()[0].segment.sentence) << "kept out of the speech frames";
  SynthesisOptions o;
  const AnimationPlan plain = planAnimation(th, SpeechInput::fromText("Hello there. Goodbye now."), o);
  const AnimationPlan smile =
      planAnimation(th, SpeechInput::fromText("Hello there. Expr(mouth, smile_1, 1200, 100) Goodbye now."), o);
  const AnimationPlan half =
      planAnimation(th, SpeechInput::fromText("Hello there. Expr(mouth, smile_1, 1200, 50) Goodbye now."), o);
  EXPECT_NEAR(smile.audio.duration().count() - plain.audio.duration().count(), 1.2, 1e-3) << "a silence of its length";
  ASSERT_EQ(smile.expressionWindows.size(), 1u);
  auto [a, b] = smile.expressionWindows[0];
  EXPECT_NEAR(b - a + 1, 36, 1);
  // Neutral at its ends, widest in its middle; half the intensity, about half the widening.
  auto width = [&](const AnimationPlan& p, int i) { return th.frame(p.frames[i].mouth).mouthWidthMm; };
  const double neutral = width(smile, a), apex = width(smile, (a + b) / 2), apexHalf = width(half, (a + b) / 2);
  std::printf("smile: mouth width %.1f mm at its start, %.1f at its hold (%.1f at 50%%)\n", neutral, apex, apexHalf);
  EXPECT_GT(apex - neutral, 6.0);
  EXPECT_NEAR(apexHalf - neutral, 0.5 * (apex - neutral), 0.3 * (apex - neutral));
  // The sound is silent over the expression, and the phones say so.
  const LabelInterval* sil = smile.timeline.phones()->intervalAt(Seconds((a + b) / 2.0 / 30));
  ASSERT_NE(sil, nullptr);
  EXPECT_EQ(sil->text, "sil");
  // Rendered: the video holds the smile.
  NullProgress np;
  SynthesisReport rep =
      synthesizeVideo(th, SpeechInput::fromText("Hello there. Expr(mouth, smile_1, 1200, 100) Goodbye now."), o,
                      f.dir / "smile.mp4", np);
  EXPECT_EQ(rep.frames, static_cast<int64_t>(smile.frames.size()));
  // An expression the model lacks: a clear error naming what it has.
  try {
    planAnimation(th, SpeechInput::fromText("Hi. Expr(mouth, frown_2, 800, 50) Bye."), o);
    ADD_FAILURE() << "an unknown expression is an error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("smile_1"), std::string::npos) << e.what();
  }
}

TEST(ClosureReview, TheTalentsExactLabelsAreClosedAndABatchOfMovesUndoesAsOne) {
  // On the virtual talent the labels are exact: its closures are closed within their labels
  // and none needs a correction (GRID's, labelled by the aligner, do: GridModelTest).
  Fixture& f = fixture();
  const fs::path copy = f.dir / "model-copy";
  fs::copy(f.model, copy, fs::copy_options::recursive);
  ModelDatabase db = ModelDatabase::open(copy);
  std::vector<ClosureReview> before = reviewClosures(db);
  int closed = 0, measured = 0, suggested = 0;
  for (const auto& r : before) measured += r.measured(), closed += r.confidence >= 1, suggested += r.hasSuggestion();
  std::printf("talent: %d of %d measured closures closed within their labels, %d suggestions\n", closed, measured,
              suggested);
  ASSERT_GT(measured, 20);
  EXPECT_EQ(closed, measured);
  EXPECT_EQ(suggested, 0);
  // A batch of moves is one transaction with one history entry, undone as one.
  const ClosureReview& r = before.front();
  ASSERT_GT(r.index, 0);
  const Seconds d(0.01);
  db.moveBoundaries({{r.sentence, r.index - 1, r.labelled.begin - d}, {r.sentence, r.index, r.labelled.end - d}},
                    "two moves");
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.begin.count(), (r.labelled.begin - d).count(), 1e-9);
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.end.count(), (r.labelled.end - d).count(), 1e-9);
  EXPECT_EQ(db.history().back().description, "two moves");
  db.undo();
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.begin.count(), r.labelled.begin.count(), 1e-9);
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.end.count(), r.labelled.end.count(), 1e-9);
  db.redo();
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.end.count(), (r.labelled.end - d).count(), 1e-9);
  // A batch with a move out of range changes nothing.
  const double end = db.segments(r.sentence)[r.index].second.end.count();
  EXPECT_THROW(
      db.moveBoundaries({{r.sentence, r.index, Seconds(end + 0.001)}, {r.sentence, r.index, Seconds(999)}}, "bad"),
      DataError);
  EXPECT_NEAR(db.segments(r.sentence)[r.index].second.end.count(), end, 1e-9);
}

namespace thead::core {
namespace {

// The final video analysed back (FinalVideoCheck.h) on the talent, trained from 4 truth frames:
// measured 0.873 against the chosen samples on these two sentences, 4 of 4 closed frames (GRID
// s1: 0.910 over 20).
constexpr double kFinalVideoChosenCorrelation = 0.8;
constexpr double kFinalVideoClosedShare = 0.9;  // frames showing a closed sample that measure closed
constexpr double kBaseFrameGreyLevels = 5;      // a base frame drawn alone against its recording, inside the crop (3.0)
constexpr double kBaseFrameWrongShare = 0.01;   // ... the share of the frame outside it that is wrong

TEST(FinalVideo, TheAnalysisOfTheRenderedVideoReadsTheChosenMouths) {
  Fixture& f = fixture();
  const Session s = Session::open(f.session);
  AnalysisTraining tr = trainingFromTruth(s);
  tr.sampleRegions(s);
  const CameraIntrinsics camera = readCalibration(s.root() / "calibration.json");
  NullProgress np;
  const FaceModel faceModel =
      trainSessionFaceModel({s, tr, f.head.landmarkPositions(poseFeatures()), camera}, RecordedKernelOptions{}, np)
          .model;
  FinalVideoOptions o;
  o.sentences = {s.sentences()[0].id, s.sentences()[1].id, "no-such-sentence"};
  o.workDir = f.dir / "final";
  o.stripsDir = f.dir / "strips";
  o.strips.orderSeed = 3;  // a second set: pairs numbered in a drawn order
  const FinalVideoReport r = checkFinalVideo(*f.th, s, faceModel, camera, o, np);
  // The key names each pair written, its file is there, and the pairs' numbers are distinct.
  ASSERT_EQ(r.strips.size(), 2u);
  const std::string key = test::readBytes(o.stripsDir / "key.tsv");
  EXPECT_EQ(std::count(key.begin(), key.end(), '\n'), 3) << key;
  std::set<int> numbers;
  for (const BlindStripKey& k : r.strips) {
    char name[32];
    std::snprintf(name, sizeof name, "pair-%02d.png", k.pair);
    EXPECT_TRUE(std::filesystem::exists(o.stripsDir / name)) << name;
    EXPECT_NE(key.find(std::to_string(k.pair) + "\t" + k.sentence + "\t"), std::string::npos) << key;
    numbers.insert(k.pair);
  }
  EXPECT_EQ(numbers.size(), 2u);
  std::printf("%s\n%s\n%s\n", r.summary().c_str(), r.lowerFaceSummary().c_str(), r.baseFrameSummary().c_str());
  ASSERT_EQ(r.sentences.size(), 2u);
  // The base frames drawn alone are the recorded frames they were cut from.
  EXPECT_EQ(r.baseFrames.frames, 2 * o.baseFramesPerSentence);
  EXPECT_LT(r.baseFrames.insideError, kBaseFrameGreyLevels);
  EXPECT_LT(r.baseFrames.outsideWrongShare, kBaseFrameWrongShare);
  ASSERT_EQ(r.failures.size(), 1u);  // the sentence not in the session: reported, the rest went on
  EXPECT_NE(r.failures[0].find("no-such-sentence"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(o.workDir / (s.sentences()[0].id + ".mp4")));
  EXPECT_GE(r.chosenCorrelation, kFinalVideoChosenCorrelation);
  ASSERT_GT(r.closedChosen, 0);
  EXPECT_GE(static_cast<double>(r.closedMeasured) / r.closedChosen, kFinalVideoClosedShare);
  FinalVideoOptions none;
  EXPECT_THROW(checkFinalVideo(*f.th, s, faceModel, camera, none, np), DataError);
}

}  // namespace
}  // namespace thead::core

TEST(Preview, EveryFrameIsExplainedAndTheClockShowsTheFrameOfItsTime) {
  Fixture& f = fixture();
  SynthesisOptions o;
  o.excludeSentence = f.th->frames().front().sentence;
  const PreviewResult r = planPreview(*f.th, SpeechInput::fromText("Bob bought a big blue bag."), o);
  std::printf("%s\n", r.summary().c_str());
  ASSERT_EQ(r.frames.size(), r.plan.frames.size());
  ASSERT_FALSE(r.segments.empty());
  EXPECT_EQ(r.segments.front().firstFrame, 0);
  EXPECT_EQ(r.segments.back().lastFrame, static_cast<int>(r.frames.size()) - 1);
  double tc = 0;
  for (const auto& s : r.plan.selection.path) tc += s.targetCost;
  double segmentTc = 0;
  for (size_t s = 0; s < r.segments.size(); ++s) {
    segmentTc += r.segments[s].targetCost;
    EXPECT_NE(r.segments[s].sentence, o.excludeSentence) << "the left-out sentence is not chosen";
    if (s > 0) EXPECT_EQ(r.segments[s].firstFrame, r.segments[s - 1].lastFrame + 1);
  }
  EXPECT_NEAR(segmentTc, tc, 1e-6 * std::max(1.0, tc)) << "each search step counted once";
  int withTarget = 0;
  for (size_t i = 0; i < r.frames.size(); ++i) {
    const PreviewFrame& pf = r.frames[i];
    EXPECT_GE(pf.segment, 0);
    EXPECT_EQ(pf.mouth, r.plan.frames[i].mouth);
    EXPECT_EQ(pf.sentence, f.th->frame(pf.mouth).sentence);
    EXPECT_TRUE(std::isfinite(pf.openingMm));
    withTarget += std::isfinite(pf.targetOpeningMm);
    EXPECT_EQ(frameAtTime(r.plan.fps, static_cast<int>(r.frames.size()), pf.timeS), static_cast<int>(i));
  }
  EXPECT_GT(withTarget, static_cast<int>(r.frames.size()) * 9 / 10);
  EXPECT_EQ(r.missedClosures, 0);
  // The clock: before the start the first frame, past the end the last, none without frames.
  EXPECT_EQ(frameAtTime(30, 10, -1.0), 0);
  EXPECT_EQ(frameAtTime(30, 10, 0.0999), 2);
  EXPECT_EQ(frameAtTime(30, 10, 0.1), 3);
  EXPECT_EQ(frameAtTime(30, 10, 5.0), 9);
  EXPECT_EQ(frameAtTime(30, 0, 1.0), -1);
}
