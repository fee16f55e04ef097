// The scan fitter's facade: its body is the list of its stages.
#include "thead/mesh/ScanFit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "FitStages.h"
#include "thead/base/Error.h"

namespace thead::mesh {

bool ScanFitOptions::isValid() const {
  return interpolationWidthMm > 0 && !stiffness.empty() &&
         std::all_of(stiffness.begin(), stiffness.end(), [](double a) { return a > 0; }) &&
         iterationsPerStiffness >= 1 && landmarkWeight >= 0 && maxDistanceMm > 0 && maxNormalAngleDeg > 0 &&
         maxNormalAngleDeg <= 180 && normalNeighbours >= 3 && faceMarginMm >= 0;
}

namespace {

using detail::ScanInHead;

/// HeadModel::problem's limit on the facial parts' quads (their samples are mapped on them).
constexpr double kMaxNonPlanarity = 0.3;

/// A pair on the model: the part and vertex it follows (the nearest vertex for a landmark that
/// follows none), its offset from that vertex, its place on the scan.
struct FitPoint {
  std::string name;
  size_t part = 0;
  int vertex = 0;
  glm::dvec3 offset{0.0};
  glm::dvec3 onScan{0.0};  ///< scan frame, then head frame
};

class StageClock {
 public:
  explicit StageClock(ScanFitReport& r) : report_(r) {}
  void done(const char* name) {
    auto now = std::chrono::steady_clock::now();
    report_.stages.push_back({name, std::chrono::duration<double>(now - last_).count()});
    last_ = now;
  }

 private:
  ScanFitReport& report_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

size_t partIndex(const core::HeadModel& m, const std::string& name) {
  for (size_t i = 0; i < m.parts.size(); ++i)
    if (m.parts[i].name == name) return i;
  throw core::DataError("the model has no part \"" + name + "\"");
}

int nearestVertex(const core::HeadPart& part, const glm::dvec3& p) {
  int best = -1;
  double bestD = 1e300;
  for (size_t i = 0; i < part.vertices.size(); ++i) {
    double d = glm::length(part.vertices[i] - p);
    if (d < bestD) bestD = d, best = int(i);
  }
  if (best < 0) throw core::DataError("the model's part \"" + part.name + "\" has no vertices");
  return best;
}

std::vector<FitPoint> resolvePairs(const core::HeadModel& model, const std::vector<LandmarkPair>& pairs) {
  std::vector<FitPoint> out;
  std::set<std::string> seen;
  for (const auto& p : pairs) {
    if (!std::isfinite(p.scan.x) || !std::isfinite(p.scan.y) || !std::isfinite(p.scan.z))
      throw core::DataError("landmark \"" + p.name + "\": its place on the scan is not a finite point");
    if (!seen.insert(p.name).second) throw core::DataError("landmark \"" + p.name + "\" is paired twice");
    FitPoint f;
    f.name = p.name;
    f.onScan = p.scan;
    glm::dvec3 pos = fitPointPosition(model, p.name);
    if (p.name == kNoseTip) {
      f.part = partIndex(model, core::parts::kBase);
      f.vertex = detail::noseTipVertex(model);
    } else {
      const core::Landmark* l = model.landmark(p.name);
      f.part = partIndex(model, l->part);
      f.vertex = l->vertex >= 0 ? l->vertex : nearestVertex(model.parts[f.part], pos);
      f.offset = pos - model.parts[f.part].vertices[size_t(f.vertex)];
    }
    out.push_back(f);
  }
  if (out.size() < 4)
    throw core::DataError("a scan fit needs at least 4 landmark pairs, " + std::to_string(out.size()) + " given");
  return out;
}

glm::dvec3 placeOnModel(const core::HeadModel& m, const FitPoint& f) {
  return m.parts[f.part].vertices[size_t(f.vertex)] + f.offset;
}

/// Stage 1: the similarity, the model scaled by it, the pairs brought into the head frame.
Similarity stageSimilarity(core::HeadModel& head, std::vector<FitPoint>& points, ScanFitReport& report) {
  std::vector<glm::dvec3> from, to;
  for (const auto& p : points) from.push_back(placeOnModel(head, p)), to.push_back(p.onScan);
  Similarity s = similarityFromPairs(from, to);
  for (size_t i = 0; i < points.size(); ++i) {
    double e = glm::length(s.apply(from[i]) - to[i]);
    report.landmarks.push_back({points[i].name, e, e});
  }
  head.scale(glm::dvec3(s.scale));
  for (auto& p : points) {
    p.offset *= s.scale;
    p.onScan = glm::transpose(s.rotation) * (p.onScan - s.translation);
  }
  return s;
}

/// The scan in the head frame with its normals (the file's, the triangles', or estimated) and
/// the border of its holes.
ScanInHead sceneInHead(const Scan& scan, const Similarity& s, const detail::HeadCylinder& cyl, const ScanFitOptions& o,
                       std::unique_ptr<detail::NearestPoints>& index) {
  ScanInHead h;
  const glm::dmat3 rt = glm::transpose(s.rotation);
  h.points.reserve(scan.points.size());
  for (const auto& p : scan.points) h.points.emplace_back(rt * (glm::dvec3(p) - s.translation));
  index = std::make_unique<detail::NearestPoints>(h.points);
  h.index = index.get();
  std::vector<int> nb;
  std::vector<float> d2;
  std::vector<double> gaps;
  for (size_t i = 0; i < h.points.size(); i += std::max<size_t>(1, h.points.size() / 2000)) {
    index->nearestK(h.points[i], 2, nb, d2);
    if (d2.size() == 2) gaps.push_back(std::sqrt(d2[1]));
  }
  if (!gaps.empty()) {
    std::nth_element(gaps.begin(), gaps.begin() + long(gaps.size() / 2), gaps.end());
    h.spacing = gaps[gaps.size() / 2];
  }
  if (scan.normals.size() == scan.points.size()) {
    for (const auto& n : scan.normals) h.normals.emplace_back(rt * glm::dvec3(n));
  } else if (scan.isMesh()) {
    for (const auto& n : scan.vertexNormals()) h.normals.emplace_back(rt * glm::dvec3(n));
  } else {
    h.normals =
        detail::estimateNormals(h.points, *index, o.normalNeighbours, glm::vec3(0.0f, 0.0f, float(cyl.centreZ)));
  }
  // Orient every normal outward from the head's axis (files disagree on winding).
  for (size_t i = 0; i < h.points.size(); ++i) {
    glm::dvec3 out(h.points[i].x, 0.0, h.points[i].z - cyl.centreZ);
    if (glm::dot(glm::dvec3(h.normals[i]), out) < 0) h.normals[i] = -h.normals[i];
  }
  if (scan.isMesh()) {
    std::map<std::pair<uint32_t, uint32_t>, int> edgeUse;
    for (const auto& t : scan.triangles)
      for (int k = 0; k < 3; ++k) {
        uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
        ++edgeUse[{std::min(a, b), std::max(a, b)}];
      }
    h.border.assign(h.points.size(), false);
    for (const auto& [e, n] : edgeUse)
      if (n == 1) h.border[e.first] = h.border[e.second] = true;
  }
  return h;
}

/// Landmarks that follow no vertex keep their offset from the nearest vertex of their part.
struct Anchor {
  size_t part;
  int vertex;
  glm::dvec3 offset;
};
std::vector<Anchor> anchorsOf(const core::HeadModel& m) {
  std::vector<Anchor> a;
  for (const auto& l : m.landmarks) {
    size_t p = partIndex(m, l.part);
    int v = l.vertex >= 0 ? l.vertex : nearestVertex(m.parts[p], l.position);
    a.push_back({p, v, l.vertex >= 0 ? glm::dvec3(0.0) : l.position - m.parts[p].vertices[size_t(v)]});
  }
  return a;
}
void moveLandmarks(core::HeadModel& m, const std::vector<Anchor>& anchors) {
  for (size_t i = 0; i < m.landmarks.size(); ++i)
    m.landmarks[i].position = m.parts[anchors[i].part].vertices[size_t(anchors[i].vertex)] + anchors[i].offset;
}

/// Stage 2: the thesis's cylindrical interpolation of the pairs' displacements.
void stageWarp(core::HeadModel& head, const std::vector<FitPoint>& points, double width) {
  std::vector<glm::dvec3> at, to;
  for (const auto& p : points) at.push_back(placeOnModel(head, p)), to.push_back(p.onScan);
  detail::warpCylindrically(head, at, to, width, kMaxNonPlanarity);
}

/// Stage 3: non-rigid ICP, part by part; a facial part bent out of the plane its samples are
/// mapped on is kept as stage 2 left it, with a warning.
void stageRefine(core::HeadModel& head, const ScanInHead& scan, const std::vector<FitPoint>& points,
                 const ScanFitOptions& o, core::ProgressSink* progress, ScanFitReport& report) {
  std::vector<size_t> skin;
  for (size_t i = 0; i < head.parts.size(); ++i)
    if (detail::isSkinPart(head.parts[i].name)) skin.push_back(i);
  std::map<std::string, glm::dvec3> shift;
  for (size_t k = 0; k < skin.size(); ++k) {
    core::HeadPart& part = head.parts[skin[k]];
    std::vector<detail::VertexTarget> targets;
    for (const auto& p : points)
      if (p.part == skin[k]) targets.push_back({p.vertex, p.onScan - p.offset});
    const core::HeadPart before = part;
    double from = 0.3 + 0.6 * double(k) / double(skin.size()), to = 0.3 + 0.6 * double(k + 1) / double(skin.size());
    const double flatness = part.name == core::parts::kBase ? 0.0 : kMaxNonPlanarity;
    report.matchedVertices += detail::refinePart(part, scan, targets, o, flatness, progress, from, to);
    if (progress && progress->cancelRequested()) {
      report.cancelled = true;
      return;
    }
    if (part.name != core::parts::kBase && part.maxQuadNonPlanarity() > kMaxNonPlanarity) {
      report.warnings.push_back("the " + part.name + " part bent out of plane in the refinement; kept as interpolated");
      part = before;
    }
    glm::dvec3 sum(0.0);
    for (size_t i = 0; i < part.vertices.size(); ++i) sum += part.vertices[i] - before.vertices[i];
    shift[part.name] = part.vertices.empty() ? glm::dvec3(0.0) : sum / double(part.vertices.size());
  }
  for (auto& part : head.parts)
    if (!detail::isSkinPart(part.name) && shift.count(part.parent))
      for (auto& v : part.vertices) v += shift[part.parent];
}

/// Stage 4: the scan's distance to the fitted surface over the face, each pair's error, the
/// residual of each vertex.
void stageReport(const core::HeadModel& head, const ScanInHead& scan, const std::vector<FitPoint>& points,
                 const detail::HeadCylinder& cyl, const ScanFitOptions& o, ScanFitReport& report) {
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const auto& p : points) lo = glm::min(lo, p.onScan), hi = glm::max(hi, p.onScan);
  lo -= glm::dvec3(o.faceMarginMm), hi += glm::dvec3(o.faceMarginMm);
  report.faceLow = lo, report.faceHigh = hi, report.faceFrontZ = cyl.centreZ;
  std::vector<glm::vec3> face;
  for (const auto& p : scan.points)
    if (p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z > cyl.centreZ) face.push_back(p);
  report.distance = distanceToSurface(face, head);
  for (size_t i = 0; i < points.size(); ++i)
    report.landmarks[i].fittedMm = glm::length(placeOnModel(head, points[i]) - points[i].onScan);
  for (const auto& part : head.parts)
    if (detail::isSkinPart(part.name))
      report.vertexResidualMm[part.name] = detail::residualsToScan(part, scan, o.maxDistanceMm);
  for (const auto& l : report.landmarks)
    if (l.afterSimilarityMm > 10.0) {
      std::ostringstream s;
      s.precision(3);
      s << "landmark " << l.name << " is " << l.afterSimilarityMm
        << " mm from where the other pairs put it: picked at the wrong place?";
      report.warnings.push_back(s.str());
    }
}

}  // namespace

ScanFitReport fitHeadToScan(const core::HeadModel& model, const Scan& scan, const std::vector<LandmarkPair>& pairs,
                            const ScanFitOptions& o, core::ProgressSink* progress) {
  THEAD_ASSERT(o.isValid(), "invalid ScanFitOptions");
  if (auto p = model.problem()) throw core::DataError("the head model is not valid: " + *p);
  if (scan.points.empty()) throw core::DataError("the scan has no points");
  if (auto p = scan.problem()) throw core::DataError("the scan is inconsistent: " + *p);
  ScanFitReport report;
  report.scanPoints = scan.points.size();
  StageClock clock(report);
  auto say = [&](double f, const char* what) {
    if (progress) progress->report(f, what);
  };
  report.head = model;
  std::vector<FitPoint> points = resolvePairs(report.head, pairs);
  const std::vector<Anchor> anchors = anchorsOf(report.head);
  say(0.0, "aligning the model to the landmarks");
  report.similarity = stageSimilarity(report.head, points, report);
  moveLandmarks(report.head, anchors);
  clock.done("similarity");
  const detail::HeadCylinder cyl = detail::HeadCylinder::of(report.head);
  std::unique_ptr<detail::NearestPoints> index;
  say(0.1, "indexing the scan");
  ScanInHead scene = sceneInHead(scan, report.similarity, cyl, o, index);
  clock.done("scan index and normals");
  say(0.2, "interpolating the landmarks' displacements");
  stageWarp(report.head, points, o.interpolationWidthMm);
  moveLandmarks(report.head, anchors);
  clock.done("cylindrical interpolation");
  if (o.refine) {
    stageRefine(report.head, scene, points, o, progress, report);
    moveLandmarks(report.head, anchors);
    clock.done("non-rigid ICP");
    if (report.cancelled) return report;
  }
  say(0.9, "measuring the fit");
  stageReport(report.head, scene, points, cyl, o, report);
  clock.done("report");
  if (auto p = report.head.problem()) report.warnings.push_back("the fitted head has a problem: " + *p);
  say(1.0, "fitted");
  return report;
}

}  // namespace thead::mesh
