// The analysis's lips against mouths judged and marked by eye: GRID s1's inner lip opening
// (tests/data/lips/grid-s1-lips.tsv) and the lip points of GRID's other speakers on frames their
// one-frame training does not hold (grid-other-speakers-lips.tsv); how each was made in the
// README beside them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/database/ClosureReview.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Import.h"
#include "thead/session/Session.h"

namespace thead::core {
namespace {

// Closed and open as the eye judges them, at the closure check's threshold (an opening at most
// ClosureReviewOptions::closedMm is closed): the goal, 95% both ways. Measured 95.1%
// closed (116 of 122) and 97.2% open (105 of 108); before, 88.5% and 91.7%.
constexpr double kAgreement = 0.95;
// The opening against the hand-marked inner lip points (21 open frames) and 0 on the closed:
// measured 0.97 mm mean on the marked frames in this test's session of 51 sentences (0.92 on the
// 40 alone: the recorded kernels are cut from the session; 2.48 before issue 25, 1.01 before its
// goal 5) and 0.24 mm over marked and closed together. The goal is 0.5 mm; not met on the marked
// frames (docs/analysis.md).
constexpr double kMarkedMeanErrorMm = 1.3;
constexpr double kAllMeanErrorMm = 0.4;
// The held-out set (grid-s1-heldout-lips.tsv, nothing tuned on it): measured 91.7% closed (33 of
// 36: three closed lines as dark as a small gap) and 100% open (24 of 24); the goal is 95% both.
constexpr double kHeldOutAgreement = 0.88;

struct JudgedFrame {
  std::string sentence;
  int frame = 0;
  std::string state;      // closed, open, unsure
  double markedPx = NAN;  // lower - upper inner edge, where marked
};

std::vector<JudgedFrame> readFixture(const char* name = "grid-s1-lips.tsv") {
  std::ifstream in(test::sourceDir() / "tests/data/lips" / name);
  std::vector<JudgedFrame> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("sentence\t", 0) == 0) continue;
    std::istringstream ls(line);
    JudgedFrame j;
    std::string x, up, low;
    ls >> j.sentence >> j.frame >> j.state >> x >> up >> low;
    if (up != "-") j.markedPx = std::stod(low) - std::stod(up);
    out.push_back(j);
  }
  return out;
}

TEST(LipFixture, TheOpeningAgreesWithTheEyeOnGridS1) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  const std::vector<JudgedFrame> judged = readFixture();
  ASSERT_EQ(judged.size(), 240u);
  const std::vector<JudgedFrame> heldOut = readFixture("grid-s1-heldout-lips.tsv");
  ASSERT_EQ(heldOut.size(), 60u);
  std::set<std::string> sentences{"bbaf2n"};  // the training file's frame
  for (const auto& j : judged) sentences.insert(j.sentence);
  for (const auto& j : heldOut) sentences.insert(j.sentence);
  test::TempDir dir;
  ImportOptions io;
  io.layout = ImportLayout::Grid;
  io.batch.only.assign(sentences.begin(), sentences.end());
  NullProgress np;
  importRecordings(grid, dir / "g", io, np);
  Session s = Session::open(dir / "g");
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-s1-training.json");
  const std::vector<glm::dvec3> pose = buildGenericHead().landmarkPositions(poseFeatures());
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  auto [model, kernels] = trainSessionFaceModel({s, tr, pose, camera}, RecordedKernelOptions{}, np);
  BatchOptions bo;
  bo.only = io.batch.only;
  analyzeSession(s, model, camera, bo, np);

  const double closedMm = ClosureReviewOptions{}.closedMm;
  int closed = 0, closedRead = 0, open = 0, openRead = 0, marked = 0, notFound = 0;
  double markedErr = 0, allErr = 0;
  int all = 0;
  std::map<std::string, FaceTrack> tracks;
  for (const auto& j : judged) {
    if (!tracks.count(j.sentence)) tracks[j.sentence] = readFaceTrackCsv(s.analysisCsv(j.sentence));
    const FaceFrame& f = tracks[j.sentence].frames.at(static_cast<size_t>(j.frame));
    if (!f.found) {
      ++notFound;
      continue;
    }
    const double mm = f.mouthHeightMm;
    if (j.state == "closed") ++closed, closedRead += mm <= closedMm;
    if (j.state == "open") ++open, openRead += mm > closedMm;
    const double mmPerPx = f.mouthWidthMm / f.mouthWidthPx;
    if (std::isfinite(j.markedPx)) {
      const double e = std::abs(mm - j.markedPx * mmPerPx);
      markedErr += e, allErr += e, ++marked, ++all;
    } else if (j.state == "closed") {
      allErr += mm, ++all;
    }
  }
  std::printf(
      "eye-judged GRID s1 frames: %d of %d closed read closed (%.1f%%), %d of %d open read open (%.1f%%); "
      "%d not found\n",
      closedRead, closed, 100.0 * closedRead / closed, openRead, open, 100.0 * openRead / open, notFound);
  std::printf("opening against the marks: %.2f mm mean on %d marked open frames, %.2f mm on %d marked and closed\n",
              markedErr / marked, marked, allErr / all, all);
  EXPECT_LE(notFound, 2);
  EXPECT_GE(static_cast<double>(closedRead) / closed, kAgreement);
  EXPECT_GE(static_cast<double>(openRead) / open, kAgreement);
  EXPECT_LE(markedErr / marked, kMarkedMeanErrorMm);
  EXPECT_LE(allErr / all, kAllMeanErrorMm);

  // The held-out frames: closed and open as the eye judges them, nothing tuned on them.
  int hClosed = 0, hClosedRead = 0, hOpen = 0, hOpenRead = 0;
  for (const auto& j : heldOut) {
    if (!tracks.count(j.sentence)) tracks[j.sentence] = readFaceTrackCsv(s.analysisCsv(j.sentence));
    const FaceFrame& f = tracks[j.sentence].frames.at(static_cast<size_t>(j.frame));
    const bool readClosed = f.found && f.mouthHeightMm <= closedMm;
    if (j.state == "closed") ++hClosed, hClosedRead += f.found && readClosed;
    if (j.state == "open") ++hOpen, hOpenRead += f.found && !readClosed;
    if (f.found && (j.state == "closed") != readClosed)
      std::printf("  held out %s %d judged %s, read %.2f mm\n", j.sentence.c_str(), j.frame, j.state.c_str(),
                  f.mouthHeightMm);
  }
  std::printf("held-out eye-judged frames: %d of %d closed read closed (%.1f%%), %d of %d open read open (%.1f%%)\n",
              hClosedRead, hClosed, 100.0 * hClosedRead / hClosed, hOpenRead, hOpen, 100.0 * hOpenRead / hOpen);
  EXPECT_GE(static_cast<double>(hClosedRead) / hClosed, kHeldOutAgreement);
  EXPECT_GE(static_cast<double>(hOpenRead) / hOpen, kHeldOutAgreement);
}

// GRID's other speakers (issue 25, goal 5: a new talent from one marked frame): every mouth point
// within 2 px of its mark, the opening within 0.5 mm. Measured on the 20 frames (2026-12-21):
// 109 of 120 points within 2 px, 1.07 px mean, the opening 0.81 mm mean (10 of 20 within 0.5 mm;
// the misses: wide-open mouths with the lower teeth and tongue, up to 4.9 mm, and small openings
// with the upper teeth, about 1 mm); before the training files were re-marked and the corners and
// outer edges measured as an eye places them, 72 of 120, 2.15 px and 1.63 mm.
constexpr double kOtherPointsWithin2PxShare = 0.88;
constexpr double kOtherMeanPointErrorPx = 1.3;
constexpr double kOtherMeanOpeningErrorMm = 1.0;
constexpr double kOtherMouthFoundShare = 0.97;  // the goal; measured 75 of 75 frames each

struct MarkedMouth {
  std::string sentence, state;
  int frame = 0;
  glm::dvec2 right{0.0}, left{0.0};
  double midline = 0, upperOuter = 0, upperInner = 0, lowerInner = 0, lowerOuter = 0;
};

std::vector<MarkedMouth> readOtherSpeakersFixture() {
  std::ifstream in(test::sourceDir() / "tests/data/lips/grid-other-speakers-lips.tsv");
  std::vector<MarkedMouth> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("sentence\t", 0) == 0) continue;
    std::istringstream ls(line);
    MarkedMouth m;
    ls >> m.sentence >> m.frame >> m.state >> m.right.x >> m.right.y >> m.left.x >> m.left.y >> m.midline >>
        m.upperOuter >> m.upperInner >> m.lowerInner >> m.lowerOuter;
    if (ls) out.push_back(m);
  }
  return out;
}

TEST(LipFixture, TheLipsOfOtherSpeakersAgreeWithTheirMarks) {
  THEAD_REQUIRE_SHARED_DATA(others, "grid/other-speakers");
  const std::vector<MarkedMouth> marked = readOtherSpeakersFixture();
  ASSERT_EQ(marked.size(), 20u);
  const std::vector<glm::dvec3> pose = buildGenericHead().landmarkPositions(poseFeatures());
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  const double closedMm = ClosureReviewOptions{}.closedMm;
  test::TempDir dir;
  NullProgress np;
  std::map<std::string, FaceTrack> tracks;
  for (const auto& m : marked) {
    if (tracks.count(m.sentence)) continue;
    Session s = test::importOtherSpeaker(others, dir / m.sentence, m.sentence);
    AnalysisTraining tr =
        AnalysisTraining::read(test::sourceDir() / ("resources/talents/grid-" + m.sentence + "-training.json"));
    auto [model, kernels] = trainSessionFaceModel({s, tr, pose, camera}, RecordedKernelOptions{}, np);
    analyzeSession(s, model, camera, BatchOptions{}, np);
    tracks[m.sentence] = readFaceTrackCsv(s.analysisCsv(m.sentence));
    int mouths = 0;
    for (const auto& f : tracks[m.sentence].frames) mouths += f.found && !(f.flags & face_flags::kMouthLost);
    const size_t n = tracks[m.sentence].frames.size();
    std::printf("%s: the mouth found in %d of %zu frames\n", m.sentence.c_str(), mouths, n);
    EXPECT_GE(static_cast<double>(mouths) / static_cast<double>(n), kOtherMouthFoundShare) << m.sentence;
  }
  int points = 0, within = 0, states = 0;
  double pointErr = 0, openingErr = 0;
  for (const auto& m : marked) {
    const FaceTrack& t = tracks[m.sentence];
    const FaceFrame& f = t.frames.at(static_cast<size_t>(m.frame));
    ASSERT_TRUE(f.found) << m.sentence << " frame " << m.frame;
    auto at = [&](const char* n) { return f.points.at(static_cast<size_t>(t.pointIndex(n))); };
    const std::pair<const char*, glm::dvec2> marks[] = {
        {"mouth-right", m.right},
        {"mouth-left", m.left},
        {"upper-lip-outer", {m.midline, m.upperOuter}},
        {"upper-lip", {m.midline, m.upperInner}},
        {"lower-lip", {m.midline, m.lowerInner}},
        {"lower-lip-outer", {m.midline, m.lowerOuter}},
    };
    std::string off;
    for (const auto& [name, mark] : marks) {
      const double e = glm::length(at(name) - mark);
      ++points, within += e <= 2.0, pointErr += std::isfinite(e) ? e : 10.0;
      if (!(e <= 2.0)) off += " " + std::string(name) + " " + std::to_string(e).substr(0, 4) + " px";
    }
    const double mmPerPx = f.mouthWidthMm / f.mouthWidthPx;
    const double markedMm = (m.lowerInner - m.upperInner) * mmPerPx;
    openingErr += std::abs(f.mouthHeightMm - markedMm);
    states += (m.state == "closed") == (f.mouthHeightMm <= closedMm);
    std::printf("%s %2d %-6s opening %5.1f mm (marked %5.1f)%s\n", m.sentence.c_str(), m.frame, m.state.c_str(),
                f.mouthHeightMm, markedMm, off.c_str());
  }
  const double n = static_cast<double>(marked.size());
  std::printf(
      "GRID's other speakers: %d of %d mouth points within 2 px of their marks, %.2f px mean; the opening %.2f mm "
      "mean from the marks; %d of %zu frames closed / open as marked\n",
      within, points, pointErr / points, openingErr / n, states, marked.size());
  EXPECT_GE(static_cast<double>(within) / points, kOtherPointsWithin2PxShare);
  EXPECT_LE(pointErr / points, kOtherMeanPointErrorPx);
  EXPECT_LE(openingErr / n, kOtherMeanOpeningErrorMm);
  EXPECT_EQ(states, static_cast<int>(marked.size()));
}

}  // namespace
}  // namespace thead::core
