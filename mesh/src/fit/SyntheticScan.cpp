#include "thead/mesh/SyntheticScan.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "FitGeometry.h"
#include "thead/base/Error.h"

namespace thead::mesh {

bool SyntheticScanOptions::isValid() const {
  return deformationMm >= 0 && bumps >= 1 && bumpWidthMm > 0 && targetPoints >= 100 && noiseMm >= 0 &&
         holeFraction >= 0 && holeFraction < 0.9 && angleRangeDeg > 0 && angleRangeDeg <= 180 && maxTiltDeg >= 0 &&
         maxTiltDeg <= 180;
}

namespace {

/// The smooth random field: bumps at random places of the face, scaled so that the largest
/// displacement of a skin vertex is deformationMm.
void deform(core::HeadModel& m, const SyntheticScanOptions& o, std::mt19937& rng) {
  std::vector<glm::dvec3> skin;
  for (const auto& p : m.parts)
    if (detail::isSkinPart(p.name)) skin.insert(skin.end(), p.vertices.begin(), p.vertices.end());
  std::uniform_int_distribution<size_t> pick(0, skin.size() - 1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::pair<glm::dvec3, glm::dvec3>> bumps;
  for (int b = 0; b < o.bumps; ++b) {
    glm::dvec3 c = skin[pick(rng)];
    if (c.z < -40 && b % 2 == 0) c = skin[pick(rng)];  // mostly on the face
    bumps.push_back({c, glm::dvec3(g(rng), g(rng), g(rng))});
  }
  const double s2 = 2 * o.bumpWidthMm * o.bumpWidthMm;
  auto field = [&](const glm::dvec3& p) {
    glm::dvec3 d(0.0);
    for (const auto& [c, v] : bumps) d += v * std::exp(-glm::dot(p - c, p - c) / s2);
    return d;
  };
  double largest = 0;
  for (const auto& v : skin) largest = std::max(largest, glm::length(field(v)));
  const double k = largest > 0 ? o.deformationMm / largest : 0.0;
  for (auto& p : m.parts)
    for (auto& v : p.vertices) v += k * field(v);
  for (auto& l : m.landmarks)
    if (l.vertex < 0)
      l.position += k * field(l.position);
    else
      l.position = m.part(l.part)->vertices[size_t(l.vertex)];
}

/// A cylindrical range map of the skin parts: per (angle, height) cell the outermost surface.
struct RangeMap {
  int columns = 0, rows = 0;
  double angle0 = 0, angleStep = 0, y0 = 0, yStep = 0;
  std::vector<double> radius;  ///< per cell, -1: no surface
};

RangeMap scanRange(const core::HeadModel& m, const detail::HeadCylinder& cyl, const SyntheticScanOptions& o) {
  double ylo = 1e300, yhi = -1e300, area = 0;
  const double range = o.angleRangeDeg * M_PI / 180.0;
  struct Tri {
    glm::dvec3 a, b, c;
  };
  std::vector<Tri> tris;
  for (const auto& p : m.parts) {
    if (!detail::isSkinPart(p.name)) continue;
    for (const auto& t : detail::topologyOf(p).triangles) {
      Tri x{p.vertices[size_t(t[0])], p.vertices[size_t(t[1])], p.vertices[size_t(t[2])]};
      tris.push_back(x);
      for (const auto& v : {x.a, x.b, x.c}) ylo = std::min(ylo, v.y), yhi = std::max(yhi, v.y);
    }
  }
  // Cells of equal size in arc length and height, as many as targetPoints over the band.
  const double width = 2 * range * cyl.radius, height = yhi - ylo;
  area = width * height;
  const double cell = std::sqrt(area / double(o.targetPoints) * 0.8);  // about 80% of the band has surface
  RangeMap r;
  r.columns = std::max(2, int(width / cell)), r.rows = std::max(2, int(height / cell));
  r.angle0 = -range, r.angleStep = 2 * range / r.columns, r.y0 = ylo, r.yStep = height / r.rows;
  r.radius.assign(size_t(r.columns) * size_t(r.rows), -1.0);
  // Splat each triangle, sampled finer than a cell, keeping the largest radius per cell.
  for (const auto& t : tris) {
    double edge = std::max({glm::length(t.b - t.a), glm::length(t.c - t.a), glm::length(t.c - t.b)});
    int n = std::max(2, int(std::ceil(2.5 * edge / cell)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        glm::dvec3 p = t.a + (t.b - t.a) * (double(i) / n) + (t.c - t.a) * (double(j) / n);
        double a = cyl.angle(p);
        int col = int(std::floor((a - r.angle0) / r.angleStep)), row = int(std::floor((p.y - r.y0) / r.yStep));
        if (col < 0 || col >= r.columns || row < 0 || row >= r.rows) continue;
        double rad = std::hypot(p.x, p.z - cyl.centreZ);
        double& slot = r.radius[size_t(row) * size_t(r.columns) + size_t(col)];
        slot = std::max(slot, rad);
      }
  }
  return r;
}

glm::dvec3 cellPoint(const RangeMap& r, const detail::HeadCylinder& cyl, int row, int col, double radius) {
  double a = r.angle0 + (col + 0.5) * r.angleStep;
  return {radius * std::sin(a), r.y0 + (row + 0.5) * r.yStep, cyl.centreZ + radius * std::cos(a)};
}

/// Cuts holes: discs at the eyes and the mouth (where scanners lose the surface), then random
/// ones until fraction of the scanned cells are gone.
void cutHoles(RangeMap& r, const core::HeadModel& m, const detail::HeadCylinder& cyl, double fraction,
              std::mt19937& rng) {
  size_t hits = size_t(std::count_if(r.radius.begin(), r.radius.end(), [](double x) { return x > 0; }));
  size_t target = size_t(double(hits) * fraction), removed = 0;
  auto disc = [&](double angle, double y, double radiusMm) {
    for (int row = 0; row < r.rows; ++row)
      for (int col = 0; col < r.columns; ++col) {
        double& x = r.radius[size_t(row) * size_t(r.columns) + size_t(col)];
        if (x <= 0) continue;
        double da = (r.angle0 + (col + 0.5) * r.angleStep - angle) * cyl.radius, dy = r.y0 + (row + 0.5) * r.yStep - y;
        if (da * da + dy * dy < radiusMm * radiusMm && removed < target) x = -1, ++removed;
      }
  };
  for (const char* l : {core::landmarks::kEyeLeftCentre, core::landmarks::kEyeRightCentre}) {
    glm::dvec3 p = m.landmarkPosition(l);
    disc(cyl.angle(p), p.y, 7.0);
  }
  glm::dvec3 mouth =
      (m.landmarkPosition(core::landmarks::kUpperLip) + m.landmarkPosition(core::landmarks::kLowerLip)) / 2.0;
  disc(cyl.angle(mouth), mouth.y, 6.0);
  std::uniform_int_distribution<int> col(0, r.columns - 1), row(0, r.rows - 1);
  std::uniform_real_distribution<double> size(5.0, 20.0);
  for (int tries = 0; removed < target && tries < 100000; ++tries) {
    int c = col(rng), w = row(rng);
    if (r.radius[size_t(w) * size_t(r.columns) + size_t(c)] <= 0) continue;
    disc(r.angle0 + (c + 0.5) * r.angleStep, r.y0 + (w + 0.5) * r.yStep, size(rng));
  }
}

glm::dmat3 anyRotation(std::mt19937& rng);

/// A random rotation whose image of +y is within maxTiltDeg of +y.
glm::dmat3 randomRotation(std::mt19937& rng, double maxTiltDeg) {
  for (int tries = 0;; ++tries) {
    glm::dmat3 r = anyRotation(rng);
    if (maxTiltDeg >= 180 || r[1].y >= std::cos(maxTiltDeg * M_PI / 180) || tries > 10000) return r;
  }
}

glm::dmat3 anyRotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  // A uniformly random unit quaternion.
  double w = g(rng), x = g(rng), y = g(rng), z = g(rng);
  double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  glm::dmat3 r;
  r[0] = {1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)};
  r[1] = {2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)};
  r[2] = {2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)};
  return r;
}

}  // namespace

SyntheticScan makeSyntheticScan(const core::HeadModel& model, const SyntheticScanOptions& o) {
  THEAD_ASSERT(o.isValid(), "invalid SyntheticScanOptions");
  std::mt19937 rng(o.seed);
  SyntheticScan s;
  s.truth = model;
  std::uniform_real_distribution<double> scale(0.9, 1.1);
  if (o.moved) s.truth.scale(glm::dvec3(scale(rng)));
  deform(s.truth, o, rng);
  const detail::HeadCylinder cyl = detail::HeadCylinder::of(s.truth);
  RangeMap range = scanRange(s.truth, cyl, o);
  cutHoles(range, s.truth, cyl, o.holeFraction, rng);
  if (o.moved) {
    s.placement.rotation = randomRotation(rng, o.maxTiltDeg);
    std::uniform_real_distribution<double> t(-300.0, 300.0);
    s.placement.translation = {t(rng), t(rng), t(rng)};
  }
  std::normal_distribution<double> noise(0.0, o.noiseMm);
  std::vector<int> index(range.radius.size(), -1);
  for (int row = 0; row < range.rows; ++row)
    for (int col = 0; col < range.columns; ++col) {
      size_t k = size_t(row) * size_t(range.columns) + size_t(col);
      if (range.radius[k] <= 0) continue;
      index[k] = int(s.scan.points.size());
      glm::dvec3 clean = cellPoint(range, cyl, row, col, range.radius[k]);
      glm::dvec3 noisy = cellPoint(range, cyl, row, col, range.radius[k] + noise(rng));
      s.clean.emplace_back(s.placement.apply(clean));
      s.scan.points.emplace_back(s.placement.apply(noisy));
      s.scan.texcoords.emplace_back((col + 0.5f) / float(range.columns), (row + 0.5f) / float(range.rows));
    }
  if (o.asMesh)
    for (int row = 0; row + 1 < range.rows; ++row)
      for (int col = 0; col + 1 < range.columns; ++col) {
        auto at = [&](int r, int c) { return index[size_t(r) * size_t(range.columns) + size_t(c)]; };
        int a = at(row, col), b = at(row, col + 1), c = at(row + 1, col + 1), d = at(row + 1, col);
        // Counter-clockwise seen from outside (angle grows to the viewer's left... x to +x).
        if (a >= 0 && b >= 0 && c >= 0) s.scan.triangles.push_back({uint32_t(a), uint32_t(b), uint32_t(c)});
        if (a >= 0 && c >= 0 && d >= 0) s.scan.triangles.push_back({uint32_t(a), uint32_t(c), uint32_t(d)});
      }
  else
    s.scan.texcoords.clear();
  const int noseTip = detail::noseTipVertex(model);  // the generic head's, as the fitter pairs it
  for (const auto& name : scanLandmarkNames()) {
    glm::dvec3 p = name == kNoseTip ? s.truth.part(core::parts::kBase)->vertices[size_t(noseTip)]
                                    : fitPointPosition(s.truth, name);
    s.pairs.push_back({name, s.placement.apply(p)});
  }
  return s;
}

}  // namespace thead::mesh
