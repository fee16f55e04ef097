// The renderer: coverage, depth, culling and blending on the CPU, and the OpenGL back end
// giving the same picture as the CPU one.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "thead/geometry/Pose.h"
#include "thead/model/GenericHead.h"
#include "thead/render/Renderer.h"

namespace thead::core {
namespace {

/// A square of side `size` mm facing the camera at depth z (camera frame, mm), centred on the
/// optical axis.
RenderMesh square(float size, float z) {
  RenderMesh m;
  float h = size / 2;
  // Counter-clockwise seen from the camera's side in head axes = seen by the viewer.
  m.positions = {{-h, -h, z}, {h, -h, z}, {h, h, z}, {-h, h, z}};
  m.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

/// Head-to-camera for a model drawn with head axes (y up, z to the viewer) 800 mm away.
glm::dmat4 frontal() {
  Pose p;
  p.translationMm = {0, 0, 800};
  return p.headToCamera();
}

cv::Mat solid(cv::Scalar c, int channels = 3) { return cv::Mat(8, 8, channels == 3 ? CV_8UC3 : CV_8UC4, c); }

TEST(CpuRenderer, CoversTheProjectedSquare) {
  CameraIntrinsics cam = CameraIntrinsics::withFieldOfView(200, 200, 40);
  auto r = makeRenderer(RendererKind::Cpu, cam);
  RenderMesh sq = square(100, 0);
  cv::Mat tex = solid({0, 0, 255});
  DrawCall c;
  c.mesh = &sq;
  c.texture = &tex;
  c.modelToCamera = frontal();
  r->begin({0, 0, 0});
  r->draw(c);
  cv::Mat img = r->finish();
  // Half-width in pixels: fx * 50 / 800.
  double half = cam.fx * 50 / 800;
  int inside = 0, expected = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      bool in = std::abs(x - cam.cx) < half - 0.5 && std::abs(y - cam.cy) < half - 0.5;
      bool out = std::abs(x - cam.cx) > half + 0.5 || std::abs(y - cam.cy) > half + 0.5;
      bool red = img.at<cv::Vec3b>(y, x)[2] > 0;
      if (in) ++expected, inside += red;
      if (out) EXPECT_FALSE(red) << x << "," << y;
    }
  EXPECT_EQ(inside, expected);
}

TEST(CpuRenderer, DepthCullingAndBlending) {
  CameraIntrinsics cam = CameraIntrinsics::withFieldOfView(100, 100, 40);
  auto r = makeRenderer(RendererKind::Cpu, cam);
  RenderMesh nearSq = square(60, 20), farSq = square(100, 0);
  cv::Mat red = solid({0, 0, 255}), blue = solid({255, 0, 0}), halfGreen = solid({0, 255, 0, 128}, 4);
  DrawCall c;
  c.modelToCamera = frontal();
  c.ambient = 1, c.diffuse = 0;
  // Near first, then far: the depth test keeps the near one in the middle.
  r->begin({0, 0, 0});
  c.mesh = &nearSq, c.texture = &red;
  r->draw(c);
  c.mesh = &farSq, c.texture = &blue;
  r->draw(c);
  cv::Mat img = r->finish();
  EXPECT_EQ(img.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(img.at<cv::Vec3b>(50, 57), cv::Vec3b(255, 0, 0)) << "the far square around the near one";
  // Seen from behind, a square is culled.
  RenderMesh back = farSq;
  for (auto& t : back.triangles) std::swap(t.y, t.z);
  r->begin({0, 0, 0});
  c.mesh = &back, c.texture = &blue;
  r->draw(c);
  EXPECT_EQ(r->finish().at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 0));
  // Alpha 128/255 over blue: Eq. 2-1.
  r->begin({0, 0, 0});
  c.mesh = &farSq, c.texture = &blue;
  r->draw(c);
  c.mesh = &nearSq, c.texture = &halfGreen, c.blend = true;
  r->draw(c);
  cv::Vec3b px = r->finish().at<cv::Vec3b>(50, 50);
  EXPECT_NEAR(px[0], 255 * (1 - 128 / 255.0), 1);
  EXPECT_NEAR(px[1], 128, 1);
}

TEST(Renderer, OpenGlGivesTheCpuPicture) {
  if (!openGlAvailable()) GTEST_SKIP() << "no offscreen OpenGL context here (EGL)";
  CameraIntrinsics cam = CameraIntrinsics::talentDefault(320, 240);
  auto cpu = makeRenderer(RendererKind::Cpu, cam);
  auto gl = makeRenderer(RendererKind::OpenGl, cam);
  EXPECT_EQ(gl->kind(), RendererKind::OpenGl);
  HeadModel head = buildGenericHead();
  std::vector<RenderMesh> meshes;
  for (const auto& p : head.parts) meshes.push_back(RenderMesh::fromPart(p));
  // A checker texture, so that texture coordinates matter.
  cv::Mat tex(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      tex.at<cv::Vec3b>(y, x) = ((x / 8 + y / 8) % 2) ? cv::Vec3b(200, 180, 160) : cv::Vec3b(60, 90, 140);
  Pose pose = Pose::articulated({4, -7, 2}, {0, -45, -95}, {0, 0, 0}, {0, -30, 800});
  cv::Mat pictures[2];
  Renderer* rs[2] = {cpu.get(), gl.get()};
  for (int k = 0; k < 2; ++k) {
    rs[k]->begin({150, 112, 62});
    for (const auto& m : meshes) {
      DrawCall c;
      c.mesh = &m;
      c.texture = &tex;
      c.modelToCamera = pose.headToCamera();
      rs[k]->draw(c);
    }
    pictures[k] = rs[k]->finish();
  }
  cv::Mat diff;
  cv::absdiff(pictures[0], pictures[1], diff);
  double mean = cv::mean(diff)[0];
  cv::Mat big = diff.reshape(1) > 40;
  double share = cv::countNonZero(big) / static_cast<double>(diff.total() * 3);
  // Same picture within a small tolerance: rasterization differs only along edges.
  EXPECT_LT(mean, 1.5);
  EXPECT_LT(share, 0.01);
}

}  // namespace
}  // namespace thead::core
