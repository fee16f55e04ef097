// POSIT (thesis §2.6.3) against known poses: exact points give the exact pose, for coplanar and
// non-coplanar points; noisy points give errors of the size Fig. 2.24 shows; bad input is refused.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "thead/analysis/PoseStudy.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/model/GenericHead.h"

namespace thead::core {
namespace {

constexpr double kExactDeg = 1e-6, kExactMm = 1e-5;

std::vector<glm::dvec3> posePoints() {
  HeadModel m = buildGenericHead();
  std::vector<glm::dvec3> p;
  for (const char* n : {landmarks::kEyeLeftOuter, landmarks::kEyeLeftInner, landmarks::kEyeRightInner,
                        landmarks::kEyeRightOuter, landmarks::kNostrilLeft, landmarks::kNostrilRight})
    p.push_back(m.landmarkPosition(n));
  return p;
}

std::vector<Pose> poses() {
  std::vector<Pose> out;
  for (glm::dvec3 a : {glm::dvec3(0, 0, 0), glm::dvec3(8, -6, 3), glm::dvec3(-10, 10, -5), glm::dvec3(4, 9, 10)})
    out.push_back(Pose::articulated(a, {0, -45, -95}, {5, -3, 10}, {0, -30, 800}));
  return out;
}

TEST(Posit, ExactPointsGiveTheExactPoseOnTheFace) {
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(640, 480);
  auto pts = posePoints();
  for (const Pose& truth : poses()) {
    PoseEstimate e = estimatePosePosit(pts, projectPoints(pts, truth, cam), cam);
    EXPECT_TRUE(e.converged);
    EXPECT_LT(glm::length(e.pose.rotationDeg - truth.rotationDeg), kExactDeg)
        << e.pose.rotationDeg.x << " " << e.pose.rotationDeg.y;
    EXPECT_LT(glm::length(e.pose.translationMm - truth.translationMm), kExactMm);
    EXPECT_LT(e.rmsErrorPx, 1e-6);
    EXPECT_LT(e.iterations, 25);
    EXPECT_FALSE(e.coplanar) << "the nostrils are 20 mm in front of the eye corners";
  }
}

TEST(Posit, CoplanarPointsUseBothBranchesAndFindTheRightOne) {
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(640, 480);
  // Eye corners and nostrils flattened onto one plane: the case of the thesis.
  auto pts = posePoints();
  for (auto& p : pts) p.z = 0;
  for (const Pose& truth : poses()) {
    PoseEstimate e = estimatePosePosit(pts, projectPoints(pts, truth, cam), cam);
    EXPECT_TRUE(e.coplanar);
    EXPECT_LT(glm::length(e.pose.rotationDeg - truth.rotationDeg), 1e-4)
        << "it " << e.iterations << " conv " << e.converged << " rms " << e.rmsErrorPx << " " << truth.rotationDeg.x
        << " " << truth.rotationDeg.y << " got " << e.pose.rotationDeg.x << " " << e.pose.rotationDeg.y;
    EXPECT_LT(glm::length(e.pose.translationMm - truth.translationMm), 1e-3);
  }
}

TEST(Posit, NoisyPointsGiveSmallErrors) {
  PoseStudyOptions o;
  o.perturbationsPx = {0.5, 2.0};
  o.samples = 2000;
  PoseStudy s = runPoseStudy(posePoints(), o);
  ASSERT_FALSE(s.rows.empty());
  for (const auto& r : s.rows) {
    if (r.method == "posit" || r.method == "sqpnp") EXPECT_EQ(r.solved, 2000) << r.method;
    if (r.method == "ippe") EXPECT_EQ(r.solved, 0) << "IPPE needs coplanar points";
    if (r.method == "posit" && r.perturbationPx == 0.5) {
      EXPECT_LT(r.meanAngleDeg, 1.5);
      EXPECT_LT(r.meanDepthMm, 15);
    }
  }
  // Errors grow with the perturbation.
  EXPECT_LT(s.rows[0].meanAngleDeg, s.rows[s.rows.size() / 2].meanAngleDeg);
  // Flattened onto a plane (the thesis's model), IPPE solves too.
  o.coplanar = true;
  PoseStudy flat = runPoseStudy(posePoints(), o);
  for (const auto& r : flat.rows)
    if (r.method != "iterative") EXPECT_EQ(r.solved, 2000) << r.method;
}

// Beyond the thesis: the Levenberg-Marquardt polish reprojects noisy points better than POSIT's
// fixed point, and a model that is not the person's (the nostrils 6 mm off) much better.
constexpr double kPolishGain = 0.9;  // polished mean reprojection error <= 0.9 x POSIT's

TEST(Posit, PolishReprojectsBetterThanPositAlone) {
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(640, 480);
  auto pts = posePoints();
  auto wrong = pts;
  wrong[4].z += 6, wrong[5].z += 6;
  for (const auto* model : {&pts, &wrong}) {
    double plain = 0, polished = 0, anglePlain = 0, anglePolished = 0;
    uint64_t seed = 7;
    for (const Pose& truth : poses()) {
      for (int rep = 0; rep < 50; ++rep) {
        auto img = projectPoints(pts, truth, cam);
        for (auto& p : img) {
          seed = seed * 6364136223846793005ull + 1442695040888963407ull;
          p += glm::dvec2(static_cast<double>((seed >> 33) % 2001) / 1000.0 - 1.0,
                          static_cast<double>((seed >> 13) % 2001) / 1000.0 - 1.0);
        }
        PositOptions off;
        off.refine = false;
        PoseEstimate a = estimatePosePosit(*model, img, cam, off), b = estimatePosePosit(*model, img, cam);
        plain += a.rmsErrorPx, polished += b.rmsErrorPx;
        anglePlain += glm::length(a.pose.rotationDeg - truth.rotationDeg);
        anglePolished += glm::length(b.pose.rotationDeg - truth.rotationDeg);
      }
    }
    std::printf("%s model: reprojection %.3f -> %.3f px, angle error %.2f -> %.2f deg (sum over 200 poses / 200)\n",
                model == &pts ? "true" : "wrong-nose", plain / 200, polished / 200, anglePlain / 200,
                anglePolished / 200);
    EXPECT_LE(polished, kPolishGain * plain);
    if (model == &pts) EXPECT_LT(anglePolished, anglePlain);  // with the true model the pose is better too
  }
}

TEST(Posit, RefusesTooFewOrDegeneratePoints) {
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(640, 480);
  std::vector<glm::dvec3> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<glm::dvec2> img(3, glm::dvec2(0.0));
  EXPECT_THROW(estimatePosePosit(three, img, cam), DataError);
  std::vector<glm::dvec3> line{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  EXPECT_THROW(estimatePosePosit(line, std::vector<glm::dvec2>(4, glm::dvec2(1.0)), cam), DataError);
  EXPECT_THROW(estimatePosePosit(posePoints(), std::vector<glm::dvec2>(5), cam), DataError);
}

}  // namespace
}  // namespace thead::core
