// The generic head model: its parts, landmarks and validation; the files in resources/ match
// the code that builds them; model folders round-trip and bad ones are refused clearly.
#include <cmath>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/GenericHead.h"

namespace thead::core {
namespace {

constexpr double kMm = 1e-3;  // positions written to OBJ with 7 significant digits

TEST(GenericHead, HasEveryPartAndLandmarkAndIsValid) {
  HeadModel m = buildGenericHead();
  EXPECT_EQ(m.problem(), std::nullopt);
  for (const auto& p : requiredParts()) EXPECT_NE(m.part(p), nullptr) << p;
  for (const auto& l : requiredLandmarks()) EXPECT_NE(m.landmark(l), nullptr) << l;
  // The mouth is on the order of 60 quads (Fig. 2.3), in rings around the opening.
  const HeadPart* mouth = m.part(parts::kMouth);
  EXPECT_EQ(mouth->quadCount(), 64u);
  ASSERT_TRUE(mouth->grid);
  EXPECT_LE(mouth->maxQuadNonPlanarity(), 0.3);
  EXPECT_EQ(m.part(parts::kGlobeLeft)->parent, parts::kEyeLeft);
}

TEST(GenericHead, AnatomyIsWhereAHeadHasIt) {
  HeadModel m = buildGenericHead();
  auto at = [&](const char* n) { return m.landmarkPosition(n); };
  // The talent's left is +x: outer left corner right of the inner one, and symmetric.
  EXPECT_GT(at(landmarks::kEyeLeftOuter).x, at(landmarks::kEyeLeftInner).x);
  EXPECT_NEAR(at(landmarks::kEyeLeftOuter).x, -at(landmarks::kEyeRightOuter).x, kMm);
  EXPECT_NEAR(glm::length(at(landmarks::kEyeLeftOuter) - at(landmarks::kEyeRightOuter)), 90, 5);  // outer canthi ~90 mm
  EXPECT_NEAR(glm::length(at(landmarks::kMouthLeft) - at(landmarks::kMouthRight)), 50, 1);
  EXPECT_LT(at(landmarks::kNostrilLeft).y, at(landmarks::kEyeLeftInner).y);
  EXPECT_LT(at(landmarks::kMouthLeft).y, at(landmarks::kNostrilLeft).y);
  EXPECT_GT(at(landmarks::kBrowLeftInner).y, at(landmarks::kEyeLeftInner).y);
  // The centre of rotation is behind the face, the neck base below it.
  EXPECT_LT(at(landmarks::kSkullBase).z, -60);
  EXPECT_LT(at(landmarks::kNeckBase).y, at(landmarks::kSkullBase).y - 100);
  // Lips closed in the neutral model: the inner lip midpoints coincide.
  EXPECT_NEAR(glm::length(at(landmarks::kUpperLip) - at(landmarks::kLowerLip)), 0, kMm);
}

TEST(GenericHead, ResourceFilesMatchTheCode) {
  HeadModel built = buildGenericHead();
  HeadModel shipped = mesh::readHeadModel(test::sourceDir() / "resources/model/generic");
  ASSERT_EQ(shipped.parts.size(), built.parts.size())
      << "regenerate with: thead model generate -o resources/model/generic";
  for (size_t i = 0; i < built.parts.size(); ++i) {
    const auto &a = built.parts[i], &b = shipped.parts[i];
    EXPECT_EQ(a.name, b.name);
    ASSERT_EQ(a.vertices.size(), b.vertices.size()) << a.name;
    ASSERT_EQ(a.faces, b.faces) << a.name << ": quads kept as quads, in order";
    for (size_t v = 0; v < a.vertices.size(); ++v)
      ASSERT_LT(glm::length(a.vertices[v] - b.vertices[v]), 0.01) << a.name << " vertex " << v;
    ASSERT_EQ(a.grid.has_value(), b.grid.has_value());
  }
  for (const auto& l : built.landmarks)
    EXPECT_LT(glm::length(built.landmarkPosition(l.name) - shipped.landmarkPosition(l.name)), 0.01) << l.name;
}

TEST(HeadModelIo, RoundTripsAndDescribesTheHierarchy) {
  test::TempDir dir;
  HeadModel m = buildGenericHead().scaledTo(95, 75);
  mesh::writeHeadModel(m, dir.path());
  HeadModel back = mesh::readHeadModel(dir.path());
  EXPECT_NEAR(
      std::abs(back.landmarkPosition(landmarks::kEyeLeftOuter).x - back.landmarkPosition(landmarks::kEyeRightOuter).x),
      95, 0.01);
  std::string desc = readTextFile(dir / "model.json").utf8;
  EXPECT_NE(desc.find("\"parent\": \"eye-left\""), std::string::npos);
  EXPECT_NE(desc.find("\"skull-base\""), std::string::npos);
}

TEST(HeadModelIo, RefusesBadFoldersClearly) {
  test::TempDir dir;
  EXPECT_THROW(mesh::readHeadModel(dir.path()), IoError);  // no model.json
  mesh::writeHeadModel(buildGenericHead(), dir.path());
  std::string desc = readTextFile(dir / "model.json").utf8;
  // Another version.
  std::string v2 = desc;
  v2.replace(v2.find("\"version\": 1"), 12, "\"version\": 2");
  test::writeBytes(dir / "model.json", v2);
  try {
    mesh::readHeadModel(dir.path());
    FAIL() << "a version-2 model was read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("version 2"), std::string::npos) << e.what();
  }
  // A missing part file.
  test::writeBytes(dir / "model.json", desc);
  std::filesystem::remove(dir / "teeth.obj");
  EXPECT_THROW(mesh::readHeadModel(dir.path()), IoError);
  // Malformed JSON names the file.
  test::writeBytes(dir / "model.json", "{ not json");
  try {
    mesh::readHeadModel(dir.path());
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("model.json"), std::string::npos) << e.what();
  }
}

TEST(HeadModel, ValidationFindsBrokenModels) {
  HeadModel m = buildGenericHead();
  HeadModel noTeeth = m;
  noTeeth.parts.pop_back();
  ASSERT_TRUE(noTeeth.problem());
  EXPECT_NE(noTeeth.problem()->find("teeth"), std::string::npos);
  HeadModel badLandmark = m;
  badLandmark.landmarks[0].vertex = 100000;
  EXPECT_TRUE(badLandmark.problem());
  HeadModel bent = m;
  bent.part(parts::kMouth)->vertices[bent.part(parts::kMouth)->grid->vertex(3, 2)].z += 30;
  ASSERT_TRUE(bent.problem());
  EXPECT_NE(bent.problem()->find("bent"), std::string::npos);
}

TEST(Pose, AnglesRoundTripAndTheArticulationKeepsThePivot) {
  for (glm::dvec3 a : {glm::dvec3(5, -8, 2), glm::dvec3(-10, 10, -10), glm::dvec3(0, 0, 0)}) {
    glm::dvec3 b = degreesFromRotation(rotationFromDegrees(a));
    EXPECT_NEAR(glm::length(a - b), 0, 1e-9);
  }
  const glm::dvec3 pivot(0, -45, -95), rest(0, -30, 800);
  Pose p = Pose::articulated({7, -4, 3}, pivot, {0, 0, 0}, rest);
  Pose p0 = Pose::articulated({0, 0, 0}, pivot, {0, 0, 0}, rest);
  EXPECT_NEAR(glm::length(p.toCamera(pivot) - p0.toCamera(pivot)), 0, 1e-9);
  // Frontal: head y up becomes camera y down, head z (towards the viewer) camera -z.
  EXPECT_NEAR(p0.toCamera({0, 10, 0}).y, rest.y - 10, 1e-9);
  EXPECT_NEAR(p0.toCamera({0, 0, 10}).z, rest.z - 10, 1e-9);
  // A positive turn (ry) moves the nose towards the talent's left: image right.
  Pose turn = Pose::articulated({0, 8, 0}, pivot, {0, 0, 0}, rest);
  EXPECT_GT(turn.toCamera({0, -40, 20}).x, p0.toCamera({0, -40, 20}).x);
}

TEST(Camera, ProjectsThroughThePrincipalPoint) {
  CameraIntrinsics c = CameraIntrinsics::talentDefault(640, 480);
  EXPECT_TRUE(c.isValid());
  glm::dvec2 q = c.project({0, 0, 800});
  EXPECT_DOUBLE_EQ(q.x, 319.5);
  EXPECT_DOUBLE_EQ(q.y, 239.5);
  // A 150 mm wide head at 800 mm fills ~40% of the width.
  EXPECT_NEAR(150 * c.pixelsPerMm(800) / 640, 0.4, 0.05);
  CameraIntrinsics bad = c;
  bad.fx = -1;
  std::string why;
  EXPECT_FALSE(bad.isValid(&why));
  EXPECT_FALSE(why.empty());
}

}  // namespace
}  // namespace thead::core
