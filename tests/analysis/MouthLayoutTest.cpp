// A mouth that does not sit where the person's mouth sits is flagged lost, never reported found
// (issue 25, goal 5): GRID s1's marked frame with its lips painted over in skin and a copy of
// them moved sideways onto the cheek.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Import.h"
#include "thead/session/Session.h"

namespace thead::core {
namespace {

// The copied lips are moved this share of the inner eye-corner distance: near enough for the
// lip search (0.8), further than the layout gate allows a corner (0.45).
constexpr double kShift = 0.65;

bool mouthFound(const FaceFrame& f) { return f.found && !(f.flags & face_flags::kMouthLost); }

TEST(MouthLayout, LipsAwayFromThePersonsMouthAreLostNotFound) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  test::TempDir dir;
  const Session s = test::importGridSentences(grid, dir / "g", {"bbaf2n"});
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-s1-training.json");
  tr.sampleRegions(s);
  ASSERT_FALSE(tr.frames.empty());
  const AnalysisTraining::MarkedFrame& m = tr.frames.front();
  ASSERT_FALSE(m.image.empty());
  const FaceModel model = FaceModel::train(tr, buildGenericHead().landmarkPositions(poseFeatures()));
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(m.image.cols, m.image.rows);

  const FaceFrame asIs = analyzeFrame(m.image, model, camera, nullptr, nullptr);
  ASSERT_TRUE(mouthFound(asIs)) << "flags " << asIs.flags;
  EXPECT_FALSE(asIs.flags & face_flags::kMouthOffLayout);

  // The lips' box from the marks, painted over with the skin just below it, and pasted again
  // kShift eye distances to the side.
  glm::dvec2 lo(1e9), hi(-1e9);
  for (const auto& [name, at] : m.points)
    if (name.find("mouth") == 0 || name.find("lip") != std::string::npos) lo = glm::min(lo, at), hi = glm::max(hi, at);
  const cv::Rect lips(cv::Point(static_cast<int>(lo.x) - 3, static_cast<int>(lo.y) - 3),
                      cv::Point(static_cast<int>(hi.x) + 4, static_cast<int>(hi.y) + 4));
  const cv::Mat copy = m.image(lips).clone();
  cv::Mat moved = m.image.clone();
  const cv::Rect below = lips + cv::Point(0, lips.height + 6);
  cv::resize(m.image(below), moved(lips), lips.size());
  const int dx = static_cast<int>(std::lround(kShift * model.innerEyeDistancePx));
  copy.copyTo(moved(lips + cv::Point(dx, 0)));
  const FaceFrame f = analyzeFrame(moved, model, camera, nullptr, nullptr);
  std::printf("moved lips %d px: found %d, flags %u\n", dx, f.found, f.flags);
  EXPECT_TRUE(f.found) << "the face itself is still there";
  EXPECT_FALSE(mouthFound(f)) << "the lips on the cheek are not reported as this mouth";
  EXPECT_TRUE(f.flags & face_flags::kMouthOffLayout);
  const FaceTrack names{analysisPointNames(), {}};
  EXPECT_TRUE(std::isnan(f.points.at(names.pointIndex("mouth-left")).x));
}

}  // namespace
}  // namespace thead::core
