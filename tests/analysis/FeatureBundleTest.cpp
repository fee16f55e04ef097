// The talent's feature points from the recordings: a head of known shape seen turning, its points
// found with the analysis' noise; the bundle adjustment from the generic head's points.
#include <cmath>
#include <random>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "thead/analysis/FeatureBundle.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/mesh/ScanFit.h"
#include "thead/model/GenericHead.h"

using namespace thead::core;

namespace {

/// The true head: the generic one's points with the nose standing 8 mm further out of the eye
/// plane and the outer eye corners 4 mm further back (the difference POSIT's rejections on GRID
/// s1 pointed at).
std::vector<glm::dvec3> trueHead(const std::vector<glm::dvec3>& generic, const std::vector<std::string>& names) {
  auto t = generic;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].rfind("nostril", 0) == 0) t[i].z += 8.0;
    if (names[i].find("outer") != std::string::npos && names[i].rfind("eye", 0) == 0) t[i].z -= 4.0;
  }
  return t;
}

/// Frames of the true head turning by up to turnDeg (yaw) and 0.6 of it (pitch), its points
/// projected with noisePx of noise.
std::vector<FaceTrack> recording(const std::vector<glm::dvec3>& head, const std::vector<std::string>& names,
                                 const CameraIntrinsics& cam, double turnDeg, double noisePx, int frames) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noisePx);
  FaceTrack t;
  t.pointNames = names;
  for (int f = 0; f < frames; ++f) {
    FaceFrame fr;
    fr.frame = f;
    fr.found = true;
    fr.pose.rotationDeg = {0.6 * turnDeg * std::sin(f * 0.037), turnDeg * std::sin(f * 0.023),
                           2.0 * std::sin(f * 0.011)};
    fr.pose.translationMm = {10 * std::sin(f * 0.017), -5.0, 800.0};
    for (const auto& p : projectPoints(head, fr.pose, cam)) fr.points.push_back(p + glm::dvec2(noise(rng), noise(rng)));
    t.frames.push_back(fr);
  }
  return {t};
}

/// The worst point error of the result against the truth, after bringing the truth onto the
/// result by a similarity: the video fixes the shape only up to one (the result is in the
/// prior's frame and size).
double worstShapeError(const std::vector<glm::dvec3>& result, const std::vector<glm::dvec3>& truth) {
  const auto s = thead::mesh::similarityFromPairs(truth, result);
  double w = 0;
  for (size_t i = 0; i < truth.size(); ++i) w = std::max(w, glm::length(s.apply(truth[i]) - result[i]));
  return w;
}

}  // namespace

TEST(FeatureBundle, RecoversTheNoseDepthFromFramesOfATurningHead) {
  const FeatureBundleOptions o;
  const HeadModel generic = buildGenericHead();
  const auto prior = generic.landmarkPositions(o.points);
  const auto truth = trueHead(prior, o.points);
  const auto cam = CameraIntrinsics::talentDefault(640, 480);
  const double priorError = worstShapeError(prior, truth);
  // A talent asked to turn the head (15 degrees) and one who hardly moves (4, as GRID s1).
  for (double turn : {15.0, 4.0}) {
    const auto r = adjustFeaturePoints(recording(truth, o.points, cam, turn, 0.5, 1500), cam, prior, o);
    const double err = worstShapeError(r.points, truth);
    std::printf("turning %.0f deg: reprojection %.2f -> %.2f px, worst point error %.2f mm (prior's %.2f)\n", turn,
                r.rmsBeforePx, r.rmsAfterPx, err, priorError);
    EXPECT_LT(r.rmsAfterPx, r.rmsBeforePx);
    EXPECT_LT(err, turn > 10 ? 2.0 : 0.8 * priorError);
  }
}

TEST(FeatureBundle, TooFewFramesIsAClearError) {
  const FeatureBundleOptions o;
  const auto prior = buildGenericHead().landmarkPositions(o.points);
  const auto cam = CameraIntrinsics::talentDefault(640, 480);
  EXPECT_THROW(adjustFeaturePoints(recording(prior, o.points, cam, 10, 0.5, 10), cam, prior, o), DataError);
}
