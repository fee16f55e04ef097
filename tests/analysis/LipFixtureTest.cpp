// The analysis's inner lip opening against GRID s1 mouths judged and marked by eye
// (tests/data/lips/grid-s1-lips.tsv, how it was made in the README beside it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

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
// measured 1.01 mm mean on the marked frames (2.48 before) and 0.24 mm over marked and closed
// together. The goal is 0.5 mm; not met on the marked frames (docs/analysis.md).
constexpr double kMarkedMeanErrorMm = 1.3;
constexpr double kAllMeanErrorMm = 0.4;

struct JudgedFrame {
  std::string sentence;
  int frame = 0;
  std::string state;      // closed, open, unsure
  double markedPx = NAN;  // lower - upper inner edge, where marked
};

std::vector<JudgedFrame> readFixture() {
  std::ifstream in(test::sourceDir() / "tests/data/lips/grid-s1-lips.tsv");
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
  std::set<std::string> sentences{"bbaf2n"};  // the training file's frame
  for (const auto& j : judged) sentences.insert(j.sentence);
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
}

}  // namespace
}  // namespace thead::core
