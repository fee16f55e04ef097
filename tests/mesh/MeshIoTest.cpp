#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/mesh/MeshIo.h"

using namespace thead::mesh;
using thead::test::TempDir;

namespace {
/// A unit square in the z = 0 plane (millimetres), two triangles, with texture coordinates.
TriangleMesh square() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  return m;
}
constexpr float kCoordTolerance = 1e-6f;
}  // namespace

class MeshRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(MeshRoundTrip, KeepsGeometry) {
  TempDir dir;
  auto path = dir / (std::string("square.") + GetParam());
  writeMesh(square(), path);
  TriangleMesh back = readMesh(path);
  ASSERT_EQ(back.vertices.size(), 4u);
  ASSERT_EQ(back.triangles.size(), 2u);
  EXPECT_NEAR(back.area(), 1.0, 1e-6);
  auto [lo, hi] = back.bounds();
  EXPECT_NEAR(hi.x - lo.x, 1.0f, kCoordTolerance);
  EXPECT_FALSE(back.problem());
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshRoundTrip, ::testing::Values("obj", "ply", "off"));

TEST(MeshIo, ObjKeepsTextureCoordinates) {
  TempDir dir;
  writeMesh(square(), dir / "t.obj");
  TriangleMesh back = readMesh(dir / "t.obj");
  ASSERT_EQ(back.texcoords.size(), 4u);
  EXPECT_NEAR(back.texcoords[2].x, 1.0f, kCoordTolerance);
}

TEST(MeshIo, BadInputIsAClearError) {
  TempDir dir;
  EXPECT_THROW(readMesh(dir / "missing.obj"), thead::core::IoError);
  thead::test::writeBytes(dir / "junk.ply", "this is not a mesh\n");
  EXPECT_THROW(readMesh(dir / "junk.ply"), thead::core::DataError);
  TriangleMesh broken = square();
  broken.triangles.push_back({0, 1, 9});
  EXPECT_TRUE(broken.problem());
  EXPECT_THROW(writeMesh(broken, dir / "b.obj"), thead::core::DataError);
}

TEST(PointCloudIo, RoundTripPlyAndPcd) {
  TempDir dir;
  PointCloud c;
  for (int i = 0; i < 100; ++i) c.points.push_back({i * 0.5f, -i * 1.0f, 3.0f});
  for (const char* ext : {"ply", "pcd"}) {
    auto path = dir / (std::string("c.") + ext);
    writePointCloud(c, path);
    PointCloud back = readPointCloud(path);
    ASSERT_EQ(back.points.size(), 100u) << ext;
    EXPECT_NEAR(back.points[99].x, 49.5f, kCoordTolerance);
    EXPECT_NEAR(back.points[99].y, -99.0f, kCoordTolerance);
  }
  EXPECT_THROW(readPointCloud(dir / "c.xyz"), thead::core::Error);
}
