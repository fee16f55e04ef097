#include "thead/talent/VirtualTalent.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/talent/TalentMotion.h"

namespace thead::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

cv::Vec3f vec(const cv::Scalar& s) {
  return {static_cast<float>(s[0]), static_cast<float>(s[1]), static_cast<float>(s[2])};
}
cv::Vec3f mix(cv::Vec3f a, cv::Vec3f b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  return a * static_cast<float>(1 - t) + b * static_cast<float>(t);
}
/// 0 well inside (d <= -w/2) .. 1 well outside (d >= w/2), smooth.
double step(double d, double w) {
  double t = std::clamp(d / w + 0.5, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

/// Smooth value noise in [-1, 1] over the plane, for skin blotches.
class ValueNoise {
 public:
  explicit ValueNoise(uint64_t seed) {
    SplitMix64 r(seed);
    for (auto& v : grid_) v = r.uniform(-1, 1);
  }
  double at(double x, double y) const {
    int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
    double fx = x - ix, fy = y - iy;
    fx = fx * fx * (3 - 2 * fx), fy = fy * fy * (3 - 2 * fy);
    auto g = [&](int a, int b) { return grid_[((a & 63) * 64 + (b & 63))]; };
    return (g(ix, iy) * (1 - fx) + g(ix + 1, iy) * fx) * (1 - fy) +
           (g(ix, iy + 1) * (1 - fx) + g(ix + 1, iy + 1) * fx) * fy;
  }

 private:
  double grid_[64 * 64];
};

/// Signed vertical distance (mm, negative inside) of (x, y) from a ring contour of
/// ringPoint(a, up, down): y_top(x) = up (1 - (x/a)^2)^0.425.
double ringDistance(double x, double y, double a, double up, double down) {
  if (std::abs(x) >= a) return std::abs(x) - a + 0.01;
  double f = std::pow(1 - (x / a) * (x / a), 0.425);
  double top = up * f, bottom = -down * f;
  double dv = std::max(y - top, bottom - y);
  double dh = std::abs(x) - a;
  return std::max(dv, dh);
}

/// Paints a texture: colour(x, y) over a part's planar UV box (local mm coordinates).
template <class F>
cv::Mat paint(int size, double halfWidth, double up, double down, F colour) {
  cv::Mat t(size, size, CV_8UC3);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      double u = (i + 0.5) / size, v = 1 - (j + 0.5) / size;
      cv::Vec3f c = colour(u * 2 * halfWidth - halfWidth, v * (up + down) - down);
      t.at<cv::Vec3b>(j, i) =
          cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]), cv::saturate_cast<uchar>(c[2]));
    }
  return t;
}

}  // namespace

VirtualTalent::VirtualTalent(HeadModel model, GenericHeadShape shape, TalentAppearance appearance,
                             CameraIntrinsics camera, glm::dvec3 restMm)
    : model_(std::move(model)), shape_(shape), look_(appearance), camera_(camera), rest_(restMm) {
  if (auto p = model_.problem()) throw DataError("the virtual talent's head model is invalid: " + *p);
  for (const auto& l : model_.landmarks) pointNames_.push_back(l.name);
  const ValueNoise blotch(look_.seed);
  const cv::Vec3f skin = vec(look_.skin), lips = vec(look_.lips), hair = vec(look_.hair), brows = vec(look_.brows);
  auto skinAt = [&](double x, double y) {
    double n = 0.6 * blotch.at(x / 9 + 17, y / 9 + 5) + 0.4 * blotch.at(x / 3 + 3, y / 3 + 11);
    return skin * static_cast<float>(1 + 0.05 * n);
  };

  // Base face: texels map to (longitude, latitude) like its vertices.
  {
    const int n = 512;
    cv::Mat t(n, n, CV_8UC3);
    const glm::dvec3 c = shape_.skullCentre, r = shape_.skullRadii;
    const double eyeSep = shape_.eyeSeparation / 2;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        double lon = (-100.0 + 200.0 * (i + 0.5) / n) * kPi / 180,
               lat = (-70.0 + 150.0 * (1 - (j + 0.5) / n)) * kPi / 180;
        double x = r.x * std::cos(lat) * std::sin(lon), y = c.y + r.y * std::sin(lat);
        cv::Vec3f col = skinAt(x, y);
        // Hair over the top and the sides.
        double hairline = 62 - 0.0045 * x * x;
        double side = std::abs(lon) * 180 / kPi;
        double h = std::max(step(y - hairline, 4), (side > 80 && y > -35) ? 1.0 : 0.0);
        col = mix(col, hair * static_cast<float>(1 + 0.1 * blotch.at(x / 2, y / 2)), h);
        // Nostrils.
        for (int s : {1, -1}) {
          double dx = (x - s * shape_.nostril.x) / 3.4, dy = (y - shape_.nostril.y) / 1.9;
          col = mix(col, cv::Vec3f(28, 28, 48), 1 - step(std::sqrt(dx * dx + dy * dy) - 1, 0.5));
        }
        // The mouth cavity (seen between the lips) and the eye openings behind the globes.
        double md = std::sqrt(std::pow((x - shape_.mouthCentre.x) / (shape_.mouthHalfWidth + 4), 2) +
                              std::pow((y - shape_.mouthCentre.y) / 11, 2));
        col = mix(col, cv::Vec3f(40, 36, 54) * static_cast<float>(0.6 + 0.4 * std::min(1.0, md)),
                  1 - step(md - 1.05, 0.1));
        for (int s : {1, -1}) {
          double ed = std::sqrt(std::pow((x - s * eyeSep) / (shape_.eyeHalfWidth + 2), 2) + std::pow(y / 7.5, 2));
          col = mix(col, cv::Vec3f(60, 62, 82), 1 - step(ed - 1.05, 0.1));
        }
        t.at<cv::Vec3b>(j, i) = cv::Vec3b(cv::saturate_cast<uchar>(col[0]), cv::saturate_cast<uchar>(col[1]),
                                          cv::saturate_cast<uchar>(col[2]));
      }
    textures_[parts::kBase] = t;
  }
  // Mouth: lips inside the outer lip contour, a darker line where they meet.
  {
    const double w = shape_.mouthHalfWidth;
    // Over the mouth part's bounding box (ringPart's texture coordinates).
    textures_[parts::kMouth] = paint(256, w + 25, 24, shape_.mouthPartDown, [&](double x, double y) {
      double y0 = y + 0.0;
      cv::Vec3f col = skinAt(x, y + shape_.mouthCentre.y);
      double d = ringDistance(x, y0, w, shape_.upperLipThickness, shape_.lowerLipThickness);
      double depth = std::clamp(-d / 4, 0.0, 1.0);  // darker towards the inner contour
      cv::Vec3f lip = lips * static_cast<float>(1.04 - 0.12 * depth);
      col = mix(lip, col, step(d, 0.7));
      if (std::abs(x) < w) col = mix(col * 0.55f, col, step(std::abs(y0) - 0.3, 0.5));
      return col;
    });
  }
  // Eye parts: lash line, lids, brows.
  for (int side : {1, -1}) {
    const double ew = shape_.eyeHalfWidth;
    textures_[side > 0 ? parts::kEyeLeft : parts::kEyeRight] =
        paint(256, ew + 13, 28, 15, [&, side](double x, double y) {
          cv::Vec3f col = skinAt(x + side * shape_.eyeSeparation / 2, y);
          // The lash line runs along both lids and ends at the eye corners.
          double lash = ringDistance(x, y, ew + 0.2, shape_.upperLidOpen + 1.5, shape_.lowerLid + 1.0);
          double lid = ringDistance(x, y, ew + 5, 12, 9);
          col = mix(col * 0.9f, col, step(lid, 3));
          col = mix(cv::Vec3f(36, 32, 42), col, step(lash + (y > 0 ? 0.0 : 0.6), 0.8));
          double bx = x / 19.0;
          if (std::abs(bx) < 1.15) {
            double yc = 15.5 + 1.2 * (1 - bx * bx);
            double half = 1.8 * (1 - 0.35 * bx * bx);
            double d = std::max(std::abs(y - yc) - half, (std::abs(bx) - 1) * 19);
            col = mix(brows, col, step(d, 0.8));
          }
          return col;
        });
  }
  // Globes: sclera, iris, pupil around the front pole (planar UV, radius 0.5 = the globe's).
  for (const char* name : {parts::kGlobeLeft, parts::kGlobeRight}) {
    const double R = shape_.globeRadius;
    textures_[name] = paint(128, R, R, R, [&](double x, double y) {
      double rho = std::sqrt(x * x + y * y);
      cv::Vec3f col = mix(cv::Vec3f(228, 234, 242), cv::Vec3f(190, 200, 225), std::pow(rho / R, 3));
      double ang = std::atan2(y, x);
      cv::Vec3f iris = vec(look_.iris) * static_cast<float>(0.85 + 0.25 * std::sin(ang * 23) * std::sin(ang * 7));
      iris = mix(iris, iris * 0.55f, step(rho - 5.0, 0.6));  // dark limbal ring
      col = mix(iris, col, step(rho - 5.5, 0.4));
      col = mix(cv::Vec3f(14, 14, 16), col, step(rho - 2.2, 0.3));
      return col;
    });
  }
  // Teeth: white with darker gaps between them.
  textures_[parts::kTeeth] = paint(64, 1, 1, 1, [&](double x, double y) {
    double gap = std::abs(std::sin((x + 1) * kPi * 4));
    cv::Vec3f col(214, 226, 232);
    col = mix(cv::Vec3f(150, 160, 170), col, std::min(1.0, gap * 4));
    return mix(col * 0.85f, col, std::abs(y) * 2);  // shade towards the gum lines
  });

  baseMesh_ = RenderMesh::fromPart(*model_.part(parts::kBase));
  SplitMix64 nr(look_.seed * 7919 + 1);
  noise_.resize(1 << 20);
  for (auto& v : noise_) v = static_cast<int16_t>(std::lround(look_.noiseSigma * nr.normal()));
}

PosedFace VirtualTalent::pose(const FaceState& st) const {
  PosedFace out;
  out.parts = model_.parts;
  const MouthShape& m = st.mouth;
  const glm::dvec2 mc = shape_.mouthCentre;
  for (auto& p : out.parts) {
    if (p.name == parts::kMouth && p.grid) {
      const int n = p.grid->segments;
      const double smile = std::clamp(m.smile, 0.0, 1.0);
      const double hw = m.widthMm / 2 + 6 * smile, tu = shape_.upperLipThickness, tl = shape_.lowerLipThickness;
      // The lip contours meet at the mouth corners (the commissures), as real lips do.
      const glm::dvec3 rings[5] = {
          {hw, m.upperLipMm, m.lowerLipMm},
          {hw, m.upperLipMm + tu / 2, m.lowerLipMm + tl / 2},
          {hw, m.upperLipMm + tu, m.lowerLipMm + tl},
          // At rest (lips closed, jaw up) the generic head's rings 3 and 4.
          {38 + 0.5 * (hw - shape_.mouthHalfWidth), 16 + 0.4 * m.upperLipMm, 30 + 0.4 * m.lowerLipMm + 0.5 * m.jawMm},
          {shape_.mouthHalfWidth + 25, 24, shape_.mouthPartDown + 0.25 * m.jawMm}};
      const double protrude[5] = {1, 1, 0.9, 0.35, 0};
      for (int r = 0; r < std::min(5, p.grid->rings); ++r)
        for (int s = 0; s < n; ++s) {
          glm::dvec2 q = mc + ringPoint(rings[r].x, rings[r].y, rings[r].z, s, n);
          // A smile lifts the corners: up by 4 mm at the commissures, less towards the midline.
          const double lift[5] = {1, 1, 0.9, 0.5, 0};
          const double u = (q.x - mc.x) / std::max(1.0, hw);
          q.y += smile * 4.0 * lift[r] * std::min(1.0, u * u);
          p.vertices[p.grid->vertex(r, s)] = {q.x, q.y, shape_.mouthZ(q.x, q.y, r) + protrude[r] * m.protrusionMm};
        }
    } else if ((p.name == parts::kEyeLeft || p.name == parts::kEyeRight) && p.grid) {
      const int side = p.name == parts::kEyeLeft ? 1 : -1;
      const int n = p.grid->segments;
      const double open = std::clamp(st.eyeOpen, 0.0, 1.0);
      const double ew = shape_.eyeHalfWidth, U = shape_.upperLidOpen, D = shape_.lowerLid;
      const double up0 = U * open - D * (1 - open);
      const glm::dvec3 rings[2] = {{ew, up0, D}, {ew + 1.5, up0 + 1.5, D + 1.5}};
      const double up2 = 12 - 4 * (1 - open);
      for (int r = 0; r < std::min(3, p.grid->rings); ++r)
        for (int s = 0; s < n; ++s) {
          if (r == 2 && 2 * s >= n) continue;  // the lower half of the crease ring stays
          glm::dvec2 q =
              glm::dvec2(side * shape_.eyeSeparation / 2, 0) +
              (r < 2 ? ringPoint(rings[r].x, rings[r].y, rings[r].z, s, n) : ringPoint(ew + 5, up2, 9, s, n));
          p.vertices[p.grid->vertex(r, s)] = {q.x, q.y, shape_.eyeZ(side, q.x, q.y, r)};
        }
    } else if (p.name == parts::kGlobeLeft || p.name == parts::kGlobeRight) {
      const glm::dvec3 g = shape_.globeCentre(p.name == parts::kGlobeLeft ? 1 : -1);
      const glm::dmat3 rot = rotationFromDegrees({-st.gazeDeg.y, st.gazeDeg.x, 0});
      for (auto& v : p.vertices) v = g + rot * (v - g);
    } else if (p.name == parts::kTeeth) {
      for (size_t i = 6; i < p.vertices.size(); ++i) p.vertices[i].y -= 0.8 * m.jawMm;
    }
  }
  out.pose =
      Pose::articulated(st.head.rotationDeg, model_.landmarkPosition(landmarks::kSkullBase), st.head.shiftMm, rest_);
  return out;
}

cv::Mat VirtualTalent::render(Renderer& renderer, const FaceState& state, uint64_t noiseSeed) const {
  THEAD_ASSERT(renderer.camera().width == camera_.width && renderer.camera().height == camera_.height,
               "the renderer's camera must be the talent's");
  PosedFace f = pose(state);
  const glm::dmat4 m = f.pose.headToCamera();
  renderer.begin(look_.background);
  DrawCall call;
  call.modelToCamera = m;
  call.mesh = &baseMesh_;
  call.texture = &textures_.at(parts::kBase);
  // The talent's textures never change: keys let a renderer keep them (one key per texture).
  auto key = [&](const cv::Mat& t) { return reinterpret_cast<uint64_t>(t.data); };
  call.textureKey = key(*call.texture);
  renderer.draw(call);
  for (const char* name :
       {parts::kTeeth, parts::kGlobeLeft, parts::kGlobeRight, parts::kEyeLeft, parts::kEyeRight, parts::kMouth}) {
    const HeadPart* part = nullptr;
    for (const auto& p : f.parts)
      if (p.name == name) part = &p;
    if (!part) continue;
    RenderMesh mesh = RenderMesh::fromPart(*part);
    DrawCall c = call;
    c.mesh = &mesh;
    c.texture = &textures_.at(name);
    c.textureKey = key(*c.texture);
    if (std::string(name) == parts::kTeeth) c.cullBackFaces = false;
    renderer.draw(c);
  }
  cv::Mat img = renderer.finish();
  // A soft background gradient behind the head would need a second pass; the noise is enough
  // to make the picture camera-like.
  if (look_.noiseSigma > 0) {
    SplitMix64 r(noiseSeed);
    const size_t total = img.total() * 3;
    size_t off = r.next() % noise_.size();
    uchar* px = img.ptr<uchar>(0);
    for (size_t i = 0; i < total; ++i) {
      int v = px[i] + noise_[off];
      px[i] = static_cast<uchar>(std::clamp(v, 0, 255));
      if (++off == noise_.size()) off = 0;
    }
  }
  return img;
}

FaceFrame VirtualTalent::truth(const FaceState& state) const {
  PosedFace f = pose(state);
  FaceFrame out;
  out.found = true;
  out.confidence = 1;
  out.pose = f.pose;
  auto position = [&](const Landmark& l) {  // following its vertex in the deformed part, if any
    if (l.vertex >= 0)
      for (const auto& p : f.parts)
        if (p.name == l.part) return p.vertices[l.vertex];
    return l.position;
  };
  std::map<std::string, glm::dvec3> head;
  for (const auto& l : model_.landmarks) {
    glm::dvec3 h = position(l);
    head[l.name] = h;
    out.points.push_back(camera_.project(f.pose.toCamera(h)));
  }
  auto px = [&](const char* n) { return camera_.project(f.pose.toCamera(head.at(n))); };
  out.mouthWidthPx = glm::length(px(landmarks::kMouthLeft) - px(landmarks::kMouthRight));
  out.mouthHeightPx = glm::length(px(landmarks::kUpperLip) - px(landmarks::kLowerLip));
  out.mouthWidthMm = glm::length(head.at(landmarks::kMouthLeft) - head.at(landmarks::kMouthRight));
  out.mouthHeightMm = state.mouth.gapMm();
  out.upperLipMm = state.mouth.upperLipMm;
  out.lowerLipMm = state.mouth.lowerLipMm;
  out.eyeHeightMm = (shape_.upperLidOpen + shape_.lowerLid) * std::clamp(state.eyeOpen, 0.0, 1.0);
  return out;
}

}  // namespace thead::core
