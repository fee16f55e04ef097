// Image analysis measured on the virtual talent, whose truth is known: the face found in every
// frame, feature points, mouth width and height, and pose against the truth.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/PlosiveCheck.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoReader.h"
#include "thead/media/VideoWriter.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Session.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

namespace thead::core {
namespace {

// Tolerances a little above what this version measures (colour segmentation, correlation
// kernels cut beside the eye and mouth corners, nine more per mouth corner cut from the
// recording, tracking that holds an eye corner sliding onto a closing lid and moves it with the
// nostrils, plausibility gates, POSIT polished by Levenberg-Marquardt): 130/130 found; eye
// corners and nostrils 0.30 px RMS frame by frame, 0.38 px filtered; mouth width 0.66 px (0.59
// without the recorded kernels, which help GRID more), height 0.31 px (0.71 before the lip
// opening of LipOpening.h and the edge offset learnt from the marked frames); pose 0.41 / 0.36
// degrees, depth 0.9 / 0.7 mm.
// The goals -- 0.5 px after filtering, mouth within 1 px, 0.5 degrees and 2 mm -- are
// the assertions.
constexpr double kFoundShare = 0.98;
constexpr double kPointRmsPx = 0.40;          // eye corners and nostrils, frame by frame
constexpr double kFilteredPointRmsPx = 0.50;  // after temporal filtering (the goal)
constexpr double kMouthPx = 1.0;              // width and height, mean absolute error (the goal)
constexpr double kPoseDeg = 0.5;              // mean of the largest angle error (the goal)
constexpr double kDepthMm = 2.0;              // mean |tz| error (the goal)
constexpr double kTalentShapeScore = 95;      // the tuned shape filter's quality measure (100%)

TEST(AnalysisOnTalent, FindsTheFaceAndMeasuresItAgainstTheTruth) {
  test::TempDir dir;
  TalentRecordOptions o;
  o.seed = 9;
  NullProgress np;
  HeadModel head = buildGenericHead();
  auto rec = recordTalentSession(dir / "s", {"Bin blue at f two now.", "Peter picked a peck of pickled peppers."}, head,
                                 o, np);
  ASSERT_EQ(rec.batch.done, 2);
  Session s = Session::open(dir / "s");
  AnalysisTraining training = trainingFromTruth(s, 4);
  training.write(dir / "training.json");
  AnalysisTraining back = AnalysisTraining::read(dir / "training.json");
  ASSERT_EQ(back.frames.size(), 4u);
  const std::vector<glm::dvec3> pose = head.landmarkPositions(poseFeatures());
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(o.width, o.height);
  auto [model, kr] = trainSessionFaceModel({s, back, pose, cam}, RecordedKernelOptions{}, np);
  std::printf(
      "kernels cut from the recording (%lld frames): %d mouth-corner, %d eye-corner; %d nodes empty, %d unmatched\n",
      static_cast<long long>(kr.frames), kr.mouthKernels, kr.eyeKernels, kr.emptyNodes, kr.unmatchedNodes);
  EXPECT_EQ(kr.mouthKernels, 2 * 9);  // every node of both grids reached from the marked frames
  EXPECT_EQ(kr.eyeKernels, 0);        // off by default (RecordedKernelOptions::eyeOpenings)
  {
    FaceModel withEyes = model;
    RecordedKernelOptions ro;
    ro.mouthWidths = 0;
    ro.eyeOpenings = 3;
    RecordedKernelReport er = addRecordedKernels(withEyes, s, cam, ro, np);
    EXPECT_EQ(er.eyeKernels, 4 * 3);
    EXPECT_EQ(er.mouthKernels, 0);
    ro.minNcc = 1.5;
    EXPECT_THROW(addRecordedKernels(withEyes, s, cam, ro, np), DataError);
  }
  std::printf("shape filter tuned on the 4 marked frames: %.0f%% of the elements found\n", model.shapeScan.bestScore);
  EXPECT_GE(model.shapeScan.bestScore, kTalentShapeScore);

  for (bool filtered : {false, true}) {
    SCOPED_TRACE(filtered ? "with temporal filtering" : "frame by frame");
    int frames = 0, found = 0;
    double pointSq = 0, mouthW = 0, mouthH = 0, mouthHBias = 0, angle = 0, depth = 0;
    int points = 0;
    std::vector<glm::dvec2> bias(6, glm::dvec2(0.0));
    for (const auto& sen : s.sentences()) {
      FaceTrack truth = readFaceTrackCsv(s.truthCsv(sen.id));
      auto reader = VideoReader::open(s.resolve(sen.video));
      FaceFrame prev;
      FaceTrack track;
      track.pointNames = analysisPointNames();
      for (const auto& t : truth.frames) {
        cv::Mat img = reader->frame(t.frame);
        FaceFrame f = analyzeFrame(img, model, cam, prev.found ? &prev : nullptr);
        if (f.found) prev = f;
        track.frames.push_back(f);
      }
      if (filtered) filterTrack(track, model, cam);
      for (size_t k = 0; k < truth.frames.size(); ++k) {
        const FaceFrame& t = truth.frames[k];
        const FaceFrame& f = track.frames[k];
        ++frames;
        if (!f.found) continue;
        ++found;
        for (size_t i = 0; i < 6; ++i) {
          glm::dvec2 want = t.points[static_cast<size_t>(truth.pointIndex(poseFeatures()[i]))];
          pointSq += glm::dot(f.points[i] - want, f.points[i] - want);
          bias[i] += f.points[i] - want;
          ++points;
        }
        mouthW += std::abs(f.mouthWidthPx - t.mouthWidthPx);
        mouthH += std::abs(f.mouthHeightPx - t.mouthHeightPx);
        mouthHBias += f.mouthHeightPx - t.mouthHeightPx;
        std::printf("  f%zu truth %.2f measured %.2f\n", k, t.mouthHeightPx, f.mouthHeightPx);
        glm::dvec3 da = glm::abs(f.pose.rotationDeg - t.pose.rotationDeg);
        angle += std::max({da.x, da.y, da.z});
        depth += std::abs(f.pose.translationMm.z - t.pose.translationMm.z);
      }
    }
    ASSERT_GT(found, 0);
    for (size_t i = 0; i < 6; ++i)
      std::printf("  %-16s bias %+.2f %+.2f px\n", poseFeatures()[i].c_str(), bias[i].x / found, bias[i].y / found);
    const double rms = std::sqrt(pointSq / points);
    std::printf(
        "%s: found %d of %d frames; pose points RMS %.2f px; mouth width %.2f px, height %.2f px (mean abs, bias "
        "%+.2f); "
        "pose %.2f deg, depth %.1f mm\n",
        filtered ? "filtered" : "per frame", found, frames, rms, mouthW / found, mouthH / found, mouthHBias / found,
        angle / found, depth / found);
    EXPECT_GE(found, kFoundShare * frames);
    EXPECT_LE(rms, filtered ? kFilteredPointRmsPx : kPointRmsPx);
    EXPECT_LT(mouthW / found, kMouthPx);
    EXPECT_LT(mouthH / found, kMouthPx);
    EXPECT_LT(angle / found, kPoseDeg);
    EXPECT_LT(depth / found, kDepthMm);
  }
}

// A frame with no colour (grey: no pixel in the person's skin or lip boxes): OpenCV's face
// cascade gives the face, the kernels (luminance) its six pose points, so the frame is found
// with its pose -- its mouth, which only colour finds, lost and said so.
constexpr double kGreyFramePointPx = 1.0;  // largest pose-point error
constexpr double kGreyFramePoseDeg = 1.5;

TEST(AnalysisOnTalent, FindsAGreyFrameThroughTheFaceCascade) {
  test::TempDir dir;
  TalentRecordOptions o;
  o.seed = 9;
  NullProgress np;
  HeadModel head = buildGenericHead();
  recordTalentSession(dir / "s", {"Bin blue at f two now."}, head, o, np);
  Session s = Session::open(dir / "s");
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(o.width, o.height);
  {
    // The session's camera: its calibration file; without one, assumed and said so.
    const SessionCamera calibrated = sessionCamera(s);
    EXPECT_FALSE(calibrated.assumed);
    EXPECT_TRUE(calibrated.note.empty());
    EXPECT_EQ(calibrated.camera.width, o.width);
    Session bare = s;
    bare.calibration().clear();
    const SessionCamera assumed = sessionCamera(bare);
    EXPECT_TRUE(assumed.assumed);
    EXPECT_NE(assumed.note.find("26-degree"), std::string::npos) << assumed.note;
    EXPECT_EQ(assumed.camera.width, o.width);
    bare.calibration() = "missing.json";
    EXPECT_NE(sessionCamera(bare).note.find("missing"), std::string::npos);
  }
  FaceModel model = trainSessionFaceModel({s, trainingFromTruth(s, 4), head.landmarkPositions(poseFeatures()), cam},
                                          RecordedKernelOptions{}, np)
                        .model;
  const Sentence& sen = s.sentences().front();
  FaceTrack truth = readFaceTrackCsv(s.truthCsv(sen.id));
  const FaceFrame& t = truth.frames.at(20);
  cv::Mat grey, img = VideoReader::open(s.resolve(sen.video))->frame(t.frame);
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  FaceFrame f = analyzeFrame(img, model, cam, nullptr);
  EXPECT_TRUE(f.flags & face_flags::kCascadeFace);
  ASSERT_TRUE(f.found) << "flags " << f.flags;
  EXPECT_TRUE(f.flags & face_flags::kMouthLost);
  double worst = 0;
  for (size_t i = 0; i < 6; ++i)
    worst =
        std::max(worst, glm::length(f.points[i] - t.points[static_cast<size_t>(truth.pointIndex(poseFeatures()[i]))]));
  const glm::dvec3 da = glm::abs(f.pose.rotationDeg - t.pose.rotationDeg);
  std::printf("grey frame: pose points within %.2f px, pose within %.2f degrees\n", worst,
              std::max({da.x, da.y, da.z}));
  EXPECT_LT(worst, kGreyFramePointPx);
  EXPECT_LT(std::max({da.x, da.y, da.z}), kGreyFramePoseDeg);
  // Without the cascade the frame alone has no face; with the frame before it (grey too), the
  // motion between the two gives the face's box (frame differencing), and the next frames are
  // tracked from the points found.
  {
    // A cascade that is not there is an error that says what to install, not a face source
    // silently lost.
    FaceModel broken = model;
    broken.faceCascade = "/nonexistent/haarcascade.xml";
    try {
      analyzeVideo(s.resolve(sen.video), broken, cam);
      ADD_FAILURE() << "a missing face cascade was not reported";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("opencv-data"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("/nonexistent/haarcascade.xml"), std::string::npos) << e.what();
    }
  }
  model.faceCascade.clear();
  EXPECT_EQ(analyzeFrame(img, model, cam, nullptr).flags, face_flags::kNoFace);
  auto reader = VideoReader::open(s.resolve(sen.video));
  auto greyFrame = [&](int64_t k) {
    cv::Mat g, c;
    cv::cvtColor(reader->frame(k), g, cv::COLOR_BGR2GRAY);
    cv::cvtColor(g, c, cv::COLOR_GRAY2BGR);
    return c;
  };
  cv::Mat before = greyFrame(t.frame - 1);
  FaceFrame m = analyzeFrame(img, model, cam, nullptr, &before);
  EXPECT_TRUE(m.flags & face_flags::kMotionFace);
  ASSERT_TRUE(m.found) << "flags " << m.flags;
  worst = 0;
  for (size_t i = 0; i < 6; ++i)
    worst =
        std::max(worst, glm::length(m.points[i] - t.points[static_cast<size_t>(truth.pointIndex(poseFeatures()[i]))]));
  std::printf("grey frame, no cascade: found through the motion since the frame before, pose points within %.2f px\n",
              worst);
  EXPECT_LT(worst, kGreyFramePointPx);
  int tracked = 0;
  FaceFrame prev = m;
  for (int64_t k = t.frame + 1; k < t.frame + 11; ++k) {
    FaceFrame f2 = analyzeFrame(greyFrame(k), model, cam, &prev);
    if (f2.found) prev = f2, ++tracked;
  }
  EXPECT_EQ(tracked, 10);
}

}  // namespace
}  // namespace thead::core

namespace thead::core {
namespace {

// The A/V check of §2.5 on the talent, whose video and audio are in step: its lips part at the
// end of the labelled b or p (it follows the labels), the TTS's burst comes before that
// (voiceless p: the aspiration is in the segment). Delay the audio and its labels and the check
// reads the delay.
constexpr double kLipsAtLabelS = 0.020;     // median |lips parting - labelled end|
constexpr double kBurstInSegmentS = 0.080;  // the burst within the segment's last 80 ms (or just after)
constexpr double kDelayReadS = 0.010;       // the delay read back
constexpr double kPlosivesMeasured = 0.75;  // share of b, p with a release measured (9 of 11)

TEST(PlosiveCheck, FindsTheTalentInStepAndReadsADelay) {
  test::TempDir dir;
  TalentRecordOptions o;
  o.width = 320, o.height = 240, o.seed = 4;
  NullProgress np;
  HeadModel head = buildGenericHead();
  auto rec = recordTalentSession(dir / "s", {"Peter picked a peck of pickled peppers.", "Bob bought a big blue bag."},
                                 head, o, np);
  ASSERT_EQ(rec.batch.done, 2);
  Session s = Session::open(dir / "s");
  ASSERT_EQ(truthAsAnalysis(s), 2);
  size_t plosives = 0;
  int measured = 0;
  for (const auto& sen : s.sentences()) {
    const PlosiveCheck c = checkSentencePlosives(s, sen);
    for (const auto& p : c.plosives) plosives += p.problem.rfind("no release", 0) != 0;
    measured += c.measured;
    ASSERT_TRUE(c.medianOffset.has_value()) << sen.id;
    std::printf("%s: %zu plosives, %d measured, median offset %.1f ms\n", sen.id.c_str(), c.plosives.size(), c.measured,
                1000 * c.medianOffset->count());
    std::vector<double> lipsFromLabel;
    for (const auto& p : c.plosives) {
      if (!p.offset()) continue;
      lipsFromLabel.push_back(std::abs((*p.lipsPart - p.labelled.end).count()));
      EXPECT_GT(p.burst->count(), p.labelled.end.count() - kBurstInSegmentS) << sen.id << " plosive " << p.index;
      EXPECT_LT(p.burst->count(), p.labelled.end.count() + 0.02) << sen.id << " plosive " << p.index;
    }
    ASSERT_FALSE(lipsFromLabel.empty());
    std::nth_element(lipsFromLabel.begin(), lipsFromLabel.begin() + lipsFromLabel.size() / 2, lipsFromLabel.end());
    EXPECT_LE(lipsFromLabel[lipsFromLabel.size() / 2], kLipsAtLabelS) << sen.id;

    AudioBuffer audio = decodeAudio(s.resolve(sen.audio.empty() ? sen.video : sen.audio));
    LabelTimeline labels = readLabels(s.resolve(sen.labels));
    const double delay = 0.1;
    audio.samples.insert(audio.samples.begin(), static_cast<size_t>(delay * audio.sampleRate) * audio.channels, 0.0f);
    for (auto& t : labels.tiers)
      for (auto& iv : t.intervals) iv.range = {iv.range.begin + Seconds(delay), iv.range.end + Seconds(delay)};
    labels.extent.end += Seconds(delay);
    const PlosiveCheck late = checkPlosives(audio, labels, readFaceTrackCsv(s.analysisCsv(sen.id)));
    ASSERT_TRUE(late.medianOffset.has_value());
    EXPECT_NEAR(late.medianOffset->count(), c.medianOffset->count() - delay, kDelayReadS);
  }
  EXPECT_GE(measured, kPlosivesMeasured * plosives);
  // Without analysis the sentence says what to do first.
  std::filesystem::remove(s.analysisCsv(s.sentences()[0].id));
  try {
    checkSentencePlosives(s, s.sentences()[0]);
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("thead analyze"), std::string::npos) << e.what();
  }
}

TEST(ColourClass, MaskAgreesWithThePixelTest) {
  std::vector<cv::Vec3b> samples;
  for (int i = 0; i < 50; ++i)
    samples.emplace_back(static_cast<uchar>(90 + i % 7), static_cast<uchar>(85 + i % 5),
                         static_cast<uchar>(170 + i % 9));
  ColourClass lips = ColourClass::learn("lips", samples);
  cv::Mat img(64, 64, CV_8UC3);
  cv::randu(img, cv::Scalar(0, 0, 0), cv::Scalar(256, 256, 256));
  img(cv::Rect(0, 0, 16, 16)).setTo(cv::Scalar(92, 86, 172));
  cv::Mat m = lips.mask(img);
  int disagree = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) disagree += (m.at<uchar>(y, x) != 0) != lips.contains(img.at<cv::Vec3b>(y, x));
  EXPECT_LE(disagree, 2) << "float rounding at box edges only";
  EXPECT_EQ(cv::countNonZero(m(cv::Rect(0, 0, 16, 16))), 256);
  // A copy shares the table: the same mask, whichever made it first.
  ColourClass copy = lips;
  EXPECT_EQ(cv::norm(copy.mask(img), m, cv::NORM_INF), 0);
  ColourClass fresh = ColourClass::learn("lips", samples);
  ColourClass other = fresh;
  EXPECT_EQ(cv::norm(other.mask(img), fresh.mask(img), cv::NORM_INF), 0);
  // Hue of pure colours (Eq. 2-4).
  EXPECT_NEAR(toHsl({0, 0, 255}).h, 0, 1e-9);
  EXPECT_NEAR(toHsl({0, 255, 0}).h, 120, 1e-9);
  EXPECT_NEAR(toHsl({255, 0, 0}).h, 240, 1e-9);
  EXPECT_NEAR(toHsl({128, 128, 128}).s, 0, 1e-9);
}

}  // namespace
}  // namespace thead::core

#include "thead/analysis/SessionAnalysis.h"
#include "thead/session/Import.h"

namespace thead::core {
namespace {

// GRID s1 (real video), trained on one hand-marked frame (resources/talents/grid-s1-training.json).
// Found = the face, the six pose points and the lips. Measured 99.0% on these 13 (99.6% over all
// 400; the goal is 99%).
constexpr double kGridFoundShare = 0.97;
constexpr double kGridShapeScore = 95;  // the tuned shape filter finds the 5 marked elements (100%)
// Fourteen of the 400 were recorded on another day under a warmer light (and closer): their lips
// leave the trained colour class unless the frames are white-balanced to the training skin.
constexpr double kWarmMouthShare = 0.95;  // measured 97-100% (it was 0-9% before the white balance)
constexpr double kWarmGainOff = 0.04;     // their gains differ from 1 by more than this

constexpr double kGridGreyPoseDeg = 1.0;  // a grey frame's pose against its colour analysis (filtered; measured 0.06)

TEST(AnalysisOnGrid, FindsTheFaceInMostFramesOfSpeakerS1) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  test::TempDir dir;
  Session s = test::importGridSpread(grid, dir / "g");  // every 33rd sentence of the 400
  NullProgress np;
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-s1-training.json");
  HeadModel head = buildGenericHead();
  const std::vector<glm::dvec3> pose = head.landmarkPositions(poseFeatures());
  auto [model, kr] =
      trainSessionFaceModel({s, tr, pose, CameraIntrinsics::talentDefault(360, 288)}, RecordedKernelOptions{}, np);
  ASSERT_FALSE(model.kernels.empty());
  std::printf("kernels cut from the recording (%lld frames): %d mouth-corner, %d eye-corner\n",
              static_cast<long long>(kr.frames), kr.mouthKernels, kr.eyeKernels);
  EXPECT_GT(kr.mouthKernels, 0);
  // The shape filter tuned on the one marked frame (Fig. 2.18-2.19).
  std::printf("shape filter: %.0f%% of the marked elements found\n", model.shapeScan.bestScore);
  EXPECT_GE(model.shapeScan.bestScore, kGridShapeScore);
  BatchOptions bo;
  bo.only = test::gridS1Spread();
  SessionAnalysisReport r = analyzeSession(s, model, CameraIntrinsics::talentDefault(360, 288), bo, np);
  ASSERT_GT(r.frames, 0);
  std::printf("GRID s1, %d sentences: face found in %lld of %lld frames (%.1f%%), with the mouth in %lld (%.1f%%)\n",
              r.batch.done, static_cast<long long>(r.found), static_cast<long long>(r.frames),
              100.0 * r.found / r.frames, static_cast<long long>(r.foundWithMouth),
              100.0 * r.foundWithMouth / r.frames);
  EXPECT_GE(static_cast<double>(r.foundWithMouth) / r.frames, kGridFoundShare);
  // A frame made grey: the face cascade and the kernels find it, its pose near the colour one's.
  const Sentence& sen = *s.find(test::gridS1Spread().front());
  FaceTrack track = readFaceTrackCsv(s.analysisCsv(sen.id));
  const FaceFrame& colour = track.frames.at(30);
  ASSERT_TRUE(colour.found);
  cv::Mat grey, img = VideoReader::open(s.resolve(sen.video))->frame(30);
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  FaceFrame f = analyzeFrame(img, model, CameraIntrinsics::talentDefault(360, 288), nullptr);
  EXPECT_TRUE(f.flags & face_flags::kCascadeFace);
  ASSERT_TRUE(f.found) << "flags " << f.flags;
  const glm::dvec3 da = glm::abs(f.pose.rotationDeg - colour.pose.rotationDeg);
  std::printf("GRID frame made grey: found through the face cascade, pose within %.2f degrees of the colour frame's\n",
              std::max({da.x, da.y, da.z}));
  EXPECT_LT(std::max({da.x, da.y, da.z}), kGridGreyPoseDeg);
}

constexpr double kRampMouthShare = 0.95;  // the warming-light sentence's frames found with their lips

TEST(AnalysisOnGrid, WhiteBalancesTheSentencesOfAnotherLight) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  test::TempDir dir;
  ImportOptions io;
  io.layout = ImportLayout::Grid;
  io.batch.only = {"bbaf2n", "lbak2p", "srab1s"};  // the training sentence and two of the warm ones
  NullProgress np;
  importRecordings(grid, dir / "g", io, np);
  Session s = Session::open(dir / "g");
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-s1-training.json");
  tr.sampleRegions(s);
  HeadModel head = buildGenericHead();
  FaceModel model = FaceModel::train(tr, head.landmarkPositions(poseFeatures()));
  ASSERT_FALSE(std::isnan(model.skinReferenceBgr.x));
  for (const char* id : {"lbak2p", "srab1s"}) {
    SCOPED_TRACE(id);
    FaceTrack t = analyzeVideo(s.resolve(s.find(id)->video), model, CameraIntrinsics::talentDefault(360, 288)).track;
    const int64_t mouth = framesWithMouth(t);
    const glm::dvec3 g = t.colourGains;
    std::printf("%s: gains B %.3f G %.3f R %.3f, found with the mouth in %lld of %zu frames\n", id, g.x, g.y, g.z,
                static_cast<long long>(mouth), t.frames.size());
    EXPECT_GT(std::max({std::abs(std::log(g.x)), std::abs(std::log(g.y)), std::abs(std::log(g.z))}), kWarmGainOff);
    EXPECT_GE(static_cast<double>(mouth), kWarmMouthShare * static_cast<double>(t.frames.size()));
  }
  // The training sentence itself is left as it is.
  FaceTrack t =
      analyzeVideo(s.resolve(s.find("bbaf2n")->video), model, CameraIntrinsics::talentDefault(360, 288)).track;
  EXPECT_EQ(t.colourGains, glm::dvec3(1.0));
  for (const auto& f : t.frames) EXPECT_EQ(f.colourGains, glm::dvec3(1.0));

  // Light that warms during the sentence (blue x 1 -> 0.55, red x 1 -> 1.15 over its 3 s): one
  // white balance for the sentence loses the lips at both ends; the colours re-trained block by
  // block (kColourBlockFrames) follow it.
  auto reader = VideoReader::open(s.resolve(s.find("bbaf2n")->video));
  const int64_t n = reader->frameCount();
  std::vector<cv::Mat> ramped;
  for (int64_t k = 0; k < n; ++k) {
    const double x = static_cast<double>(k) / static_cast<double>(n - 1);
    cv::Mat img;
    cv::multiply(reader->frame(k), cv::Scalar(1 - 0.45 * x, 1, 1 + 0.15 * x), img);
    ramped.push_back(img);
  }
  {
    VideoWriterOptions vo;
    vo.rate = reader->info().rate;
    vo.crf = 12;
    VideoWriter w(dir / "ramp.mp4", ramped.front().cols, ramped.front().rows, vo);
    for (const auto& img : ramped) w.write(img);
    w.finish();
  }
  FaceTrack r = analyzeVideo(dir / "ramp.mp4", model, CameraIntrinsics::talentDefault(360, 288)).track;
  const int64_t blocks = framesWithMouth(r);
  // The same frames balanced by the sentence's one gain (the median over its frames).
  const glm::dvec3 one = blockWhiteBalance(r, model, static_cast<int>(n)).front();
  FaceFrame prev;
  int64_t single = 0;
  for (const auto& img : ramped) {
    cv::Mat balanced;
    cv::multiply(img, cv::Scalar(one.x, one.y, one.z), balanced);
    FaceFrame f =
        analyzeFrame(balanced, model, CameraIntrinsics::talentDefault(360, 288), prev.found ? &prev : nullptr);
    if (f.found) prev = f;
    single += f.found && !(f.flags & face_flags::kMouthLost);
  }
  std::printf(
      "warming light: the lips found in %lld of %lld frames with the colours re-trained per %d frames, %lld with one "
      "balance for the sentence (gains first B %.2f R %.2f, last B %.2f R %.2f)\n",
      static_cast<long long>(blocks), static_cast<long long>(n), kColourBlockFrames, static_cast<long long>(single),
      r.frames.front().colourGains.x, r.frames.front().colourGains.z, r.frames.back().colourGains.x,
      r.frames.back().colourGains.z);
  EXPECT_GE(static_cast<double>(blocks), kRampMouthShare * static_cast<double>(n));
  EXPECT_GT(blocks, single);
}

}  // namespace
}  // namespace thead::core

namespace thead::core {
namespace {

// The four other GRID speakers, each trained on one frame marked by hand.
constexpr double kOtherSpeakerFoundShare = 0.97;  // issue 25's goal; measured 100% (75 of 75 frames) for each

TEST(AnalysisOnGrid, FindsTheFaceOfEachOtherSpeakerTrainedOnOneFrame) {
  THEAD_REQUIRE_SHARED_DATA(others, "grid/other-speakers");
  for (const char* id : {"brbk7n", "lbax4n", "lbbc2a", "lrwp9a"}) {
    SCOPED_TRACE(id);
    test::TempDir dir;
    NullProgress np;
    Session s = test::importOtherSpeaker(others, dir.path(), id);
    ASSERT_EQ(s.sentences().size(), 1u);
    AnalysisTraining tr =
        AnalysisTraining::read(test::sourceDir() / ("resources/talents/grid-" + std::string(id) + "-training.json"));
    HeadModel head = buildGenericHead();
    const std::vector<glm::dvec3> pose = head.landmarkPositions(poseFeatures());
    const CameraIntrinsics cam = CameraIntrinsics::talentDefault(360, 288);
    FaceModel model = trainSessionFaceModel({s, tr, pose, cam}, RecordedKernelOptions{}, np).model;
    SessionAnalysisReport r = analyzeSession(s, model, cam, BatchOptions{}, np);
    ASSERT_GT(r.frames, 0);
    EXPECT_GE(static_cast<double>(r.found) / r.frames, kOtherSpeakerFoundShare) << r.found << " of " << r.frames;
  }
}

}  // namespace
}  // namespace thead::core
