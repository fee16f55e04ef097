#include "thead/model/GenericHead.h"

#include <algorithm>
#include <cmath>

namespace thead::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBrowY = 15.5;  // brow ends above the eye centre (the talent's brows are painted there)

double gauss(double x, double y, double sx, double sy) { return std::exp(-(x * x) / (sx * sx) - (y * y) / (sy * sy)); }

/// A smooth plateau: 1 inside the ellipse (rx, ry), falling to 0 over `soft` (relative).
double plateau(double x, double y, double rx, double ry, double soft = 0.25) {
  double d = std::sqrt((x * x) / (rx * rx) + (y * y) / (ry * ry));
  if (d <= 1) return 1;
  double t = std::min(1.0, (d - 1) / soft);
  return 1 - t * t * (3 - 2 * t);
}

/// A ring-shaped part: rings of contours (half-width, up, down) around a centre, on a surface.
template <class Z>
HeadPart ringPart(std::string name, std::string parent, std::string role, glm::dvec2 centre,
                  const std::vector<glm::dvec3>& rings, int segments, Z z) {
  HeadPart p;
  p.name = std::move(name);
  p.parent = std::move(parent);
  p.role = std::move(role);
  p.grid = RingGrid{static_cast<int>(rings.size()), segments};
  p.closedOpening = true;
  const glm::dvec3 outer = rings.back();
  for (size_t r = 0; r < rings.size(); ++r)
    for (int s = 0; s < segments; ++s) {
      glm::dvec2 q = centre + ringPoint(rings[r].x, rings[r].y, rings[r].z, s, segments);
      p.vertices.push_back({q.x, q.y, z(q.x, q.y, static_cast<int>(r))});
      // Planar texture coordinates over the part's bounding box.
      p.texcoords.push_back(
          {(q.x - centre.x + outer.x) / (2 * outer.x), (q.y - centre.y + outer.z) / (outer.y + outer.z)});
    }
  for (int r = 0; r + 1 < static_cast<int>(rings.size()); ++r)
    for (int s = 0; s < segments; ++s)
      p.faces.push_back(
          {p.grid->vertex(r, s), p.grid->vertex(r + 1, s), p.grid->vertex(r + 1, s + 1), p.grid->vertex(r, s + 1)});
  return p;
}

}  // namespace

glm::dvec2 ringPoint(double halfWidth, double up, double down, int segment, int segments) {
  double th = 2 * kPi * segment / segments;
  double s = std::sin(th);
  if (std::abs(s) < 1e-12) s = 0;
  double y = s >= 0 ? up * std::pow(s, 0.85) : -down * std::pow(-s, 0.85);
  return {halfWidth * std::cos(th), y};
}

double GenericHeadShape::surfaceZ(double x, double y) const {
  const glm::dvec3& c = skullCentre;
  const glm::dvec3& r = skullRadii;
  double e = 1 - (x * x) / (r.x * r.x) - ((y - c.y) * (y - c.y)) / (r.y * r.y);
  double z = c.z + r.z * std::sqrt(std::max(0.0, e));
  // Features: nose bridge and tip, lips, chin, brow ridge, eye sockets.
  z += 8 * gauss(x, y + 18, 8, 16) + 17 * gauss(x, y + 40, 11, 9);
  z += 5 * gauss(x, y - mouthCentre.y, 30, 11);
  z += 4 * gauss(x, y + 106, 18, 9);
  z += 2.5 * gauss(std::abs(x) - eyeSeparation / 2, y - 15, 20, 5);
  z -= 4 * gauss(std::abs(x) - eyeSeparation / 2, y, 16, 9);
  return z;
}

double GenericHeadShape::baseZ(double x, double y) const {
  double z = surfaceZ(x, y);
  z -= 16 * plateau(x - mouthCentre.x, y - mouthCentre.y, mouthHalfWidth + 4, 11);
  for (int side : {1, -1}) z -= 10 * plateau(x - side * eyeSeparation / 2, y, eyeHalfWidth + 2, 7.5);
  return z;
}

glm::dvec3 GenericHeadShape::globeCentre(int side) const {
  double cx = side * eyeSeparation / 2;
  return {cx, 0, surfaceZ(cx, 0) - globeRadius + 2.5};
}

double GenericHeadShape::globeZ(int side, double x, double y) const {
  glm::dvec3 g = globeCentre(side);
  double d2 = globeRadius * globeRadius - (x - g.x) * (x - g.x) - (y - g.y) * (y - g.y);
  return d2 > 0 ? g.z + std::sqrt(d2) : surfaceZ(x, y);
}

double GenericHeadShape::eyeZ(int side, double x, double y, int ring) const {
  double zs = surfaceZ(x, y), zg = globeZ(side, x, y);
  double blend = ring == 0 ? 1.0 : ring == 1 ? 0.8 : 0.0;
  return std::max(zs, blend * zg + (1 - blend) * zs) + partOffset + (ring <= 1 ? 0.5 : 0.0);
}

HeadModel buildGenericHead(const GenericHeadShape& shape) {
  HeadModel m;
  m.name = "generic";

  // Base face: a grid over the front and sides of the head, longitude -100..100 degrees,
  // latitude -70..80 degrees.
  {
    HeadPart p;
    p.name = parts::kBase;
    p.role = "base face: skull, forehead, nose, ears region, with the mouth cavity and eye openings pushed in";
    const int nl = 40, nf = 36;
    const glm::dvec3 c = shape.skullCentre, r = shape.skullRadii;
    for (int j = 0; j <= nf; ++j)
      for (int i = 0; i <= nl; ++i) {
        double lon = (-100.0 + 200.0 * i / nl) * kPi / 180, lat = (-70.0 + 150.0 * j / nf) * kPi / 180;
        glm::dvec3 v{r.x * std::cos(lat) * std::sin(lon), c.y + r.y * std::sin(lat),
                     c.z + r.z * std::cos(lat) * std::cos(lon)};
        if (std::cos(lon) > 0) v.z = shape.baseZ(v.x, v.y);
        p.vertices.push_back(v);
        p.texcoords.push_back({static_cast<double>(i) / nl, static_cast<double>(j) / nf});
      }
    auto at = [&](int i, int j) { return j * (nl + 1) + i; };
    for (int j = 0; j < nf; ++j)
      for (int i = 0; i < nl; ++i) p.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    m.parts.push_back(std::move(p));
  }

  // Mouth: inner lip contour (the opening, closed when neutral), middle of the lips, outer lip
  // contour (vermilion border), cheeks and chin, and the outer boundary from under the nose to
  // the neck below the chin: the thesis's mouth part holds the chin so that the jaw comes with
  // the sample, its mask "extended in the chin area to accommodate open mouths" (Fig. 2.4).
  const double w = shape.mouthHalfWidth;
  // The lip contours meet at the mouth corners.
  std::vector<glm::dvec3> mouthRings{{w, 0, 0},
                                     {w, shape.upperLipThickness / 2, shape.lowerLipThickness / 2},
                                     {w, shape.upperLipThickness, shape.lowerLipThickness},
                                     {w + 13, 16, 30},
                                     {w + 25, 24, shape.mouthPartDown}};
  m.parts.push_back(ringPart(parts::kMouth, parts::kBase, "mouth: lips, cheeks and chin (Fig. 2.3)", shape.mouthCentre,
                             mouthRings, 16, [&](double x, double y, int ring) { return shape.mouthZ(x, y, ring); }));

  // Eye parts: lid contour (the opening), lash line, lid crease, brow, outer boundary.
  const double ew = shape.eyeHalfWidth;
  std::vector<glm::dvec3> eyeRings{{ew, shape.upperLidOpen, shape.lowerLid},
                                   {ew + 1.5, shape.upperLidOpen + 1.5, shape.lowerLid + 1.5},
                                   {ew + 5, 12, 9},
                                   {ew + 9, 21, 12},
                                   {ew + 13, 28, 15}};
  for (int side : {1, -1}) {
    glm::dvec2 centre{side * shape.eyeSeparation / 2, 0};
    auto z = [&, side](double x, double y, int ring) { return shape.eyeZ(side, x, y, ring); };
    m.parts.push_back(
        ringPart(side > 0 ? parts::kEyeLeft : parts::kEyeRight, parts::kBase,
                 side > 0 ? "left eye: lids, surrounding skin and brow" : "right eye: lids, surrounding skin and brow",
                 centre, eyeRings, 16, z));
  }

  // Eye globes: half spheres facing the camera.
  for (int side : {1, -1}) {
    HeadPart p;
    p.name = side > 0 ? parts::kGlobeLeft : parts::kGlobeRight;
    p.parent = side > 0 ? parts::kEyeLeft : parts::kEyeRight;
    p.role = "eye globe: half sphere, iris and pupil at the front pole";
    const glm::dvec3 g = shape.globeCentre(side);
    const int na = 8, nb = 16;
    p.vertices.push_back(g + glm::dvec3(0, 0, shape.globeRadius));
    p.texcoords.push_back({0.5, 0.5});
    for (int a = 1; a <= na; ++a)
      for (int b = 0; b < nb; ++b) {
        double al = 0.5 * kPi * a / na, be = 2 * kPi * b / nb;
        glm::dvec3 d{std::sin(al) * std::cos(be), std::sin(al) * std::sin(be), std::cos(al)};
        p.vertices.push_back(g + shape.globeRadius * d);
        p.texcoords.push_back({0.5 + 0.5 * d.x, 0.5 + 0.5 * d.y});
      }
    auto at = [&](int a, int b) { return 1 + (a - 1) * nb + ((b % nb) + nb) % nb; };
    for (int b = 0; b < nb; ++b) p.faces.push_back({0, at(1, b), at(1, b + 1)});
    for (int a = 1; a < na; ++a)
      for (int b = 0; b < nb; ++b) p.faces.push_back({at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b + 1)});
    m.parts.push_back(std::move(p));
  }

  // Teeth: the upper row fixed to the skull, the lower row following the jaw.
  {
    HeadPart p;
    p.name = parts::kTeeth;
    p.parent = parts::kMouth;
    p.role = "teeth: upper row (vertices 0-5) fixed, lower row (6-11) moves with the jaw";
    const double cy = shape.mouthCentre.y;
    const double z0 = shape.surfaceZ(0, cy) - 7;
    const double rows[2][2] = {{cy + 0.5, cy + 7}, {cy - 7.5, cy - 0.5}};
    for (int row = 0; row < 2; ++row)
      for (int k = 0; k < 2; ++k)
        for (int i = 0; i < 3; ++i) {
          double x = -21 + 21.0 * i;
          double y = rows[row][k];
          p.vertices.push_back({x, y, z0 - 0.012 * x * x});
          p.texcoords.push_back({i / 2.0, row * 0.5 + k * 0.5});
        }
    for (int row = 0; row < 2; ++row)
      for (int i = 0; i < 2; ++i) {
        int b = row * 6;
        p.faces.push_back({b + i, b + i + 1, b + 3 + i + 1, b + 3 + i});
      }
    m.parts.push_back(std::move(p));
  }

  // Landmarks.
  auto vertexLandmark = [&](const char* name, const char* part, int ring, int seg, const char* what) {
    const HeadPart* p = m.part(part);
    int v = p->grid->vertex(ring, seg);
    m.landmarks.push_back({name, part, p->vertices[v], v, what});
  };
  auto fixedLandmark = [&](const char* name, const char* part, glm::dvec3 pos, const char* what) {
    m.landmarks.push_back({name, part, pos, -1, what});
  };
  vertexLandmark(landmarks::kEyeLeftOuter, parts::kEyeLeft, 0, 0, "outer corner of the left eye");
  vertexLandmark(landmarks::kEyeLeftInner, parts::kEyeLeft, 0, 8, "inner corner of the left eye");
  vertexLandmark(landmarks::kEyeRightInner, parts::kEyeRight, 0, 0, "inner corner of the right eye");
  vertexLandmark(landmarks::kEyeRightOuter, parts::kEyeRight, 0, 8, "outer corner of the right eye");
  for (int side : {1, -1}) {
    double x = side * shape.nostril.x, y = shape.nostril.y;
    fixedLandmark(side > 0 ? landmarks::kNostrilLeft : landmarks::kNostrilRight, parts::kBase,
                  {x, y, shape.surfaceZ(x, y)}, side > 0 ? "left nostril" : "right nostril");
  }
  vertexLandmark(landmarks::kMouthLeft, parts::kMouth, 0, 0, "left mouth corner");
  vertexLandmark(landmarks::kMouthRight, parts::kMouth, 0, 8, "right mouth corner");
  vertexLandmark(landmarks::kUpperLip, parts::kMouth, 0, 4, "upper lip, inner contour, midline");
  vertexLandmark(landmarks::kLowerLip, parts::kMouth, 0, 12, "lower lip, inner contour, midline");
  vertexLandmark(landmarks::kUpperLipOuter, parts::kMouth, 2, 4, "upper lip, outer contour, midline");
  vertexLandmark(landmarks::kLowerLipOuter, parts::kMouth, 2, 12, "lower lip, outer contour, midline");
  for (int side : {1, -1}) {
    double cx = side * shape.eyeSeparation / 2;
    double xi = cx - side * 18.5, xo = cx + side * 18.5;
    const char* part = side > 0 ? parts::kEyeLeft : parts::kEyeRight;
    fixedLandmark(side > 0 ? landmarks::kBrowLeftInner : landmarks::kBrowRightInner, part,
                  {xi, kBrowY, shape.surfaceZ(xi, kBrowY) + shape.partOffset}, "inner end of the brow");
    fixedLandmark(side > 0 ? landmarks::kBrowLeftOuter : landmarks::kBrowRightOuter, part,
                  {xo, kBrowY, shape.surfaceZ(xo, kBrowY) + shape.partOffset}, "outer end of the brow");
  }
  fixedLandmark(landmarks::kEyeLeftCentre, parts::kGlobeLeft, shape.globeCentre(1), "centre of the left eye globe");
  fixedLandmark(landmarks::kEyeRightCentre, parts::kGlobeRight, shape.globeCentre(-1), "centre of the right eye globe");
  fixedLandmark(landmarks::kSkullBase, parts::kBase, {0, -45, -95},
                "base of the skull: centre of head rotation (Fig. 3.19)");
  fixedLandmark(landmarks::kNeckBase, parts::kBase, {0, -190, -100},
                "base of the neck: where head-neck shifts over the shoulders");
  return m;
}

}  // namespace thead::core
