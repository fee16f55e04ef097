// The training checked where it is made: a technician's slips in the marks and the colour
// rectangles are reported with what to fix (GRID's other speakers, one marked frame each).
#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/TrainingCheck.h"
#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Import.h"
#include "thead/session/Session.h"

namespace thead::core {
namespace {

bool anyFinding(const TrainingCheckReport& r, const std::string& a, const std::string& b = {}) {
  return std::any_of(r.findings.begin(), r.findings.end(), [&](const std::string& f) {
    return f.find(a) != std::string::npos && (b.empty() || f.find(b) != std::string::npos);
  });
}

TEST(TrainingCheck, TellsTheSlipsInAMarkedFrameAndItsColourRectangles) {
  THEAD_REQUIRE_SHARED_DATA(others, "grid/other-speakers");
  test::TempDir dir;
  Session s = test::importOtherSpeaker(others, dir.path(), "lrwp9a");
  const std::vector<glm::dvec3> pose = buildGenericHead().landmarkPositions(poseFeatures());
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  {
    // The training as shipped (marked by the rules of tests/data/lips/README.md): nothing to tell.
    AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-lrwp9a-training.json");
    tr.sampleRegions(s);
    const TrainingCheckReport r = checkTraining(tr, FaceModel::train(tr, pose), camera);
    for (const auto& f : r.findings) std::printf("shipped: %s\n", f.c_str());
    ASSERT_EQ(r.frames.size(), 1u);
    EXPECT_TRUE(r.frames[0].found);
    EXPECT_TRUE(r.ok());
  }
  // The slips this file first had: the hair rectangle on the ear (skin and hair mixed), and the
  // lower lip's outer edge marked in the shadow under the lip, 3 px low.
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-lrwp9a-training.json");
  for (auto& g : tr.regions)
    if (g.colourClass == "hair") g.rect = {108, 150, 8, 20};
  for (auto& f : tr.frames)
    for (auto& [name, p] : f.points)
      if (name == "lower-lip-outer") p.y += 3;
  tr.sampleRegions(s);
  const TrainingCheckReport r = checkTraining(tr, FaceModel::train(tr, pose), camera);
  for (const auto& f : r.findings) std::printf("slips: %s\n", f.c_str());
  EXPECT_TRUE(anyFinding(r, "lower-lip-outer"));
  EXPECT_TRUE(anyFinding(r, "skin rectangle", "hair"));
  EXPECT_FALSE(r.ok());
}

TEST(TrainingCheck, TellsALipRectangleThatGrazesTheSkin) {
  THEAD_REQUIRE_SHARED_DATA(others, "grid/other-speakers");
  test::TempDir dir;
  Session s = test::importOtherSpeaker(others, dir.path(), "lbbc2a");
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-lbbc2a-training.json");
  // The technician's slip: every lip rectangle drawn 3 px higher, over the skin above the lip.
  for (auto& g : tr.regions)
    if (g.colourClass == "lips") g.rect.y -= 3;
  tr.sampleRegions(s);
  const FaceModel model = FaceModel::train(tr, buildGenericHead().landmarkPositions(poseFeatures()));
  const TrainingCheckReport r = checkTraining(tr, model, CameraIntrinsics::talentDefault(360, 288));
  for (const auto& f : r.findings) std::printf("%s\n", f.c_str());
  // Told on the marked frame itself: its mouth points land far from their marks (the skin above
  // the lip is unlike the cheeks' skin samples, so the colour classes alone do not show it).
  EXPECT_TRUE(anyFinding(r, "mouth-", "lips rectangle"));
}

TEST(TrainingCheck, RejectsInvalidOptions) {
  TrainingCheckOptions o;
  o.pointTolerancePx = 0;
  EXPECT_THROW(checkTraining(AnalysisTraining{}, FaceModel{}, CameraIntrinsics::talentDefault(360, 288), o), DataError);
}

}  // namespace
}  // namespace thead::core
