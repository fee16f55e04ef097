#include "ScanPicture.h"

#include <cstdio>

#include <glm/gtc/matrix_transform.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/render/ColourScale.h"
#include "thead/render/Renderer.h"

namespace thead::app {
namespace {

constexpr int kTile = 360;               // pixels a side of each view
constexpr double kViewDistanceMm = 900;  // camera to the object's centre
constexpr double kFieldOfViewDeg = 22;

core::RenderMesh scanMesh(const mesh::Scan& scan, const glm::mat3& rotation, const glm::vec3& shift) {
  core::RenderMesh m;
  for (const auto& p : scan.points) m.positions.push_back(rotation * p + shift);
  m.texcoords = scan.texcoords.empty() ? std::vector<glm::vec2>(scan.points.size(), glm::vec2(0.5f)) : scan.texcoords;
  for (const auto& t : scan.triangles) m.triangles.push_back({t[0], t[1], t[2]});
  m.computeNormals();
  return m;
}

cv::Mat textureOf(const mesh::Scan& scan) {
  if (!scan.texture.empty()) {
    cv::Mat t = cv::imread(scan.texture.string(), cv::IMREAD_COLOR);
    if (!t.empty()) return t;
  }
  return cv::Mat(4, 4, CV_8UC3, cv::Scalar(170, 180, 200));
}

/// Draws a point cloud as dots (a scan without triangles), depth-sorted, shaded by depth.
cv::Mat drawPoints(const std::vector<glm::vec3>& pts, const glm::dmat4& toCamera, const core::CameraIntrinsics& cam) {
  cv::Mat img(cam.height, cam.width, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::Mat depth(cam.height, cam.width, CV_32F, cv::Scalar(1e30f));
  for (const auto& p : pts) {
    glm::dvec4 c = toCamera * glm::dvec4(glm::dvec3(p), 1.0);
    if (c.z <= 1) continue;
    glm::dvec2 px = cam.project(glm::dvec3(c));
    int x = int(std::lround(px.x)), y = int(std::lround(px.y));
    if (x < 0 || y < 0 || x >= cam.width || y >= cam.height || depth.at<float>(y, x) < c.z) continue;
    depth.at<float>(y, x) = float(c.z);
    int shade = std::clamp(int(255 - (c.z - (kViewDistanceMm - 150)) * 0.8), 60, 255);
    img.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(shade), uchar(shade), uchar(shade));
  }
  return img;
}

cv::Mat renderView(const core::RenderMesh& mesh, const cv::Mat& texture, const glm::dmat4& toCamera, core::Renderer& r,
                   bool lit) {
  core::DrawCall dc;
  dc.mesh = &mesh;
  dc.texture = &texture;
  dc.modelToCamera = toCamera;
  dc.cullBackFaces = false;
  if (!lit) dc.ambient = 1.0f, dc.diffuse = 0.0f;
  r.begin(cv::Scalar(40, 40, 40));
  r.draw(dc);
  return r.finish();
}

/// Camera looking at the origin from direction dir (object frame), up as given.
glm::dmat4 lookFrom(const glm::dvec3& dir, const glm::dvec3& up) {
  glm::dmat4 view = glm::lookAt(dir * kViewDistanceMm, glm::dvec3(0.0), up);
  glm::dmat4 flip(1.0);
  flip[1][1] = -1, flip[2][2] = -1;  // OpenGL's camera axes to the project's (x right, y down, z ahead)
  return flip * view;
}

void label(cv::Mat& img, const std::string& text) {
  cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 230, 255}, 1, cv::LINE_AA);
}

void write(const cv::Mat& img, const std::filesystem::path& out) {
  if (!cv::imwrite(out.string(), img)) throw core::IoError("cannot write the picture", core::ErrorContext::inFile(out));
}

}  // namespace

void writeScanViews(const mesh::Scan& scan, const std::filesystem::path& out) {
  auto [lo, hi] = scan.bounds();
  const glm::vec3 centre = (lo + hi) * 0.5f;
  const core::RenderMesh mesh = scanMesh(scan, glm::mat3(1.0f), -centre);
  const cv::Mat texture = textureOf(scan);
  auto cam = core::CameraIntrinsics::withFieldOfView(kTile, kTile, kFieldOfViewDeg);
  auto r = core::makeRenderer(core::RendererKind::Cpu, cam);
  std::vector<cv::Mat> tiles;
  const glm::dvec3 dirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const char* names[6] = {"from +x", "from -x", "from +y", "from -y", "from +z", "from -z"};
  std::vector<glm::vec3> shifted;
  if (!scan.isMesh())
    for (const auto& p : scan.points) shifted.push_back(p - centre);
  for (int i = 0; i < 6; ++i) {
    glm::dvec3 up = std::abs(dirs[i].y) > 0.5 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    glm::dmat4 toCamera = lookFrom(dirs[i], up);
    cv::Mat img = scan.isMesh() ? renderView(mesh, texture, toCamera, *r, scan.texture.empty())
                                : drawPoints(shifted, toCamera, cam);
    label(img, names[i]);
    tiles.push_back(img);
  }
  cv::Mat top, bottom, all;
  cv::hconcat(std::vector<cv::Mat>(tiles.begin(), tiles.begin() + 3), top);
  cv::hconcat(std::vector<cv::Mat>(tiles.begin() + 3, tiles.end()), bottom);
  cv::vconcat(top, bottom, all);
  write(all, out);
}

void writeFitPicture(const mesh::Scan& scan, const mesh::ScanFitReport& fit, double scaleMm,
                     const std::filesystem::path& out) {
  // Everything in the head frame: the scan brought there by the fit's rotation and translation.
  const glm::mat3 rt = glm::mat3(glm::transpose(fit.similarity.rotation));
  const glm::vec3 shift = -(rt * glm::vec3(fit.similarity.translation));
  const glm::vec3 centre(0.0f, -20.0f, 0.0f);  // between the eyes and the mouth
  core::RenderMesh scanInHead = scanMesh(scan, rt, shift - centre);
  auto cam = core::CameraIntrinsics::withFieldOfView(kTile, kTile, kFieldOfViewDeg);
  auto r = core::makeRenderer(core::RendererKind::Cpu, cam);
  const glm::dmat4 front = lookFrom({0, 0, 1}, {0, 1, 0}), side = lookFrom({0.8, 0, 0.6}, {0, 1, 0});
  std::vector<cv::Mat> tiles;
  const cv::Mat scanTexture = textureOf(scan);
  for (const auto& view : {front, side}) {
    cv::Mat img;
    if (scan.isMesh()) {
      img = renderView(scanInHead, scanTexture, view, *r, scan.texture.empty());
    } else {
      std::vector<glm::vec3> pts;
      for (const auto& p : scan.points) pts.push_back(rt * p + shift - centre);
      img = drawPoints(pts, view, cam);
    }
    label(img, "scan");
    tiles.push_back(img);
  }
  // The fitted skin coloured by residual through a one-row colour-scale texture.
  const cv::Mat scale = core::colourScaleTexture(), grey(4, 4, CV_8UC3, cv::Scalar(175, 185, 200));
  std::vector<core::RenderMesh> shaded, coloured;
  for (const auto& part : fit.head.parts) {
    if (part.name.rfind("globe", 0) == 0 || part.name == core::parts::kTeeth) continue;
    core::RenderMesh m = core::RenderMesh::fromPart(part);
    for (auto& p : m.positions) p -= centre;
    shaded.push_back(m);
    auto it = fit.vertexResidualMm.find(part.name);
    if (it != fit.vertexResidualMm.end() && it->second.size() == m.positions.size())
      for (size_t i = 0; i < m.texcoords.size(); ++i) {
        float d = it->second[i];
        m.texcoords[i] = core::colourScaleTexcoord(d, scaleMm);
      }
    coloured.push_back(m);
  }
  auto drawParts = [&](const std::vector<core::RenderMesh>& meshes, const cv::Mat& texture, const glm::dmat4& view,
                       bool lit) {
    r->begin(cv::Scalar(40, 40, 40));
    for (const auto& m : meshes) {
      core::DrawCall dc;
      dc.mesh = &m;
      dc.texture = &texture;
      dc.modelToCamera = view;
      if (!lit) dc.ambient = 0.75f, dc.diffuse = 0.3f;
      r->draw(dc);
    }
    return r->finish();
  };
  for (const auto& view : {front, side}) {
    cv::Mat img = drawParts(shaded, grey, view, true);
    label(img, "fitted head");
    tiles.push_back(img);
  }
  for (const auto& view : {front, side}) {
    cv::Mat img = drawParts(coloured, scale, view, false);
    label(img, "distance to the scan");
    tiles.push_back(img);
  }
  cv::Mat top, middle, all;
  cv::hconcat(std::vector<cv::Mat>{tiles[0], tiles[2], tiles[4]}, top);
  cv::hconcat(std::vector<cv::Mat>{tiles[1], tiles[3], tiles[5]}, middle);
  cv::vconcat(top, middle, all);
  // The scale bar under the residual views.
  cv::Mat bar(60, all.cols, CV_8UC3, cv::Scalar(40, 40, 40));
  const int x0 = 2 * kTile + 20, x1 = 3 * kTile - 20;
  for (int x = x0; x < x1; ++x)
    cv::line(bar, {x, 10}, {x, 28}, cv::Scalar(core::colourScaleBgr(double(x - x0) / (x1 - x0))));
  char text[160];
  for (int k = 0; k <= 4; ++k) {
    std::snprintf(text, sizeof text, "%.1f", scaleMm * k / 4);
    cv::putText(bar, text, {x0 + (x1 - x0) * k / 4 - 10, 48}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {230, 230, 230}, 1,
                cv::LINE_AA);
  }
  cv::putText(bar, "mm (grey: no scan near)", {x0 - 250, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {230, 230, 230}, 1,
              cv::LINE_AA);
  std::snprintf(text, sizeof text, "face: mean %.2f, median %.2f, 95%% %.2f mm over %zu points", fit.distance.mean,
                fit.distance.median, fit.distance.p95, fit.distance.points);
  cv::putText(bar, text, {10, 48}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {230, 230, 230}, 1, cv::LINE_AA);
  cv::vconcat(all, bar, all);
  write(all, out);
}

}  // namespace thead::app
