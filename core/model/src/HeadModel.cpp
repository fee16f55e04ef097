#include "thead/model/HeadModel.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "thead/base/Error.h"

namespace thead::core {

const std::vector<std::string>& requiredParts() {
  static const std::vector<std::string> p{parts::kBase,      parts::kMouth,      parts::kEyeLeft, parts::kEyeRight,
                                          parts::kGlobeLeft, parts::kGlobeRight, parts::kTeeth};
  return p;
}

const std::vector<std::string>& requiredLandmarks() {
  using namespace landmarks;
  static const std::vector<std::string> l{
      kEyeLeftOuter,   kEyeLeftInner,   kEyeRightInner, kEyeRightOuter,  kNostrilLeft,   kNostrilRight,  kMouthLeft,
      kMouthRight,     kUpperLip,       kLowerLip,      kUpperLipOuter,  kLowerLipOuter, kBrowLeftInner, kBrowLeftOuter,
      kBrowRightInner, kBrowRightOuter, kEyeLeftCentre, kEyeRightCentre, kSkullBase,     kNeckBase};
  return l;
}

size_t HeadPart::quadCount() const {
  return static_cast<size_t>(std::count_if(faces.begin(), faces.end(), [](const auto& f) { return f.size() == 4; }));
}

double HeadPart::maxQuadNonPlanarity() const {
  double worst = 0;
  for (const auto& f : faces) {
    if (f.size() != 4) continue;
    const glm::dvec3 &a = vertices[f[0]], &b = vertices[f[1]], &c = vertices[f[2]], &d = vertices[f[3]];
    glm::dvec3 n = glm::cross(b - a, c - a);
    double len = glm::length(n);
    if (len < 1e-12) n = glm::cross(c - a, d - a), len = glm::length(n);
    if (len < 1e-12) continue;  // degenerate (a closed lip contour): flat by definition
    double size = 0.5 * (glm::length(c - a) + glm::length(d - b));  // mean diagonal
    if (size < 1e-9) continue;
    worst = std::max(worst, std::abs(glm::dot(d - a, n / len)) / size);
  }
  return worst;
}

const HeadPart* HeadModel::part(const std::string& n) const {
  for (const auto& p : parts)
    if (p.name == n) return &p;
  return nullptr;
}

HeadPart* HeadModel::part(const std::string& n) {
  for (auto& p : parts)
    if (p.name == n) return &p;
  return nullptr;
}

const Landmark* HeadModel::landmark(const std::string& n) const {
  for (const auto& l : landmarks)
    if (l.name == n) return &l;
  return nullptr;
}

glm::dvec3 HeadModel::landmarkPosition(const std::string& n) const {
  const Landmark* l = landmark(n);
  if (!l) throw DataError("the head model has no landmark \"" + n + "\"");
  if (l->vertex >= 0) {
    const HeadPart* p = part(l->part);
    if (p && l->vertex < static_cast<int>(p->vertices.size())) return p->vertices[l->vertex];
  }
  return l->position;
}

std::vector<glm::dvec3> HeadModel::landmarkPositions(const std::vector<std::string>& names) const {
  std::vector<glm::dvec3> out;
  out.reserve(names.size());
  for (const auto& n : names) out.push_back(landmarkPosition(n));
  return out;
}

std::optional<std::string> HeadModel::problem(double maxNonPlanar) const {
  std::set<std::string> names;
  for (const auto& p : parts) {
    if (!names.insert(p.name).second) return "part \"" + p.name + "\" appears twice";
    if (p.vertices.empty()) return "part \"" + p.name + "\" has no vertices";
    if (p.texcoords.size() != p.vertices.size())
      return "part \"" + p.name + "\" has " + std::to_string(p.texcoords.size()) + " texture coordinates for " +
             std::to_string(p.vertices.size()) + " vertices";
    for (size_t f = 0; f < p.faces.size(); ++f) {
      if (p.faces[f].size() < 3)
        return "part \"" + p.name + "\" face " + std::to_string(f) + " has fewer than 3 vertices";
      for (int v : p.faces[f])
        if (v < 0 || v >= static_cast<int>(p.vertices.size()))
          return "part \"" + p.name + "\" face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " of " +
                 std::to_string(p.vertices.size());
    }
    if (p.faces.empty()) return "part \"" + p.name + "\" has no faces";
    if (p.grid && static_cast<size_t>(p.grid->rings * p.grid->segments) > p.vertices.size())
      return "part \"" + p.name + "\" has fewer vertices than its grid of " + std::to_string(p.grid->rings) + " x " +
             std::to_string(p.grid->segments);
    double bent = p.grid ? p.maxQuadNonPlanarity() : 0.0;  // the facial parts; the base face is any surface
    if (bent > maxNonPlanar)
      return "part \"" + p.name + "\" has a quad bent out of its plane by " + std::to_string(bent) +
             " of its diagonal (at most " + std::to_string(maxNonPlanar) + ")";
  }
  for (const auto& p : parts)
    if (!p.parent.empty() && !names.count(p.parent))
      return "part \"" + p.name + "\" hangs from unknown part \"" + p.parent + "\"";
  for (const auto& r : requiredParts())
    if (!names.count(r)) return "the model lacks the part \"" + r + "\"";
  for (const auto& l : landmarks) {
    const HeadPart* p = part(l.part);
    if (!p) return "landmark \"" + l.name + "\" belongs to unknown part \"" + l.part + "\"";
    if (l.vertex >= static_cast<int>(p->vertices.size()))
      return "landmark \"" + l.name + "\" follows vertex " + std::to_string(l.vertex) + " of part \"" + l.part +
             "\", which has " + std::to_string(p->vertices.size());
  }
  for (const auto& r : requiredLandmarks())
    if (!landmark(r)) return "the model lacks the landmark \"" + r + "\"";
  return std::nullopt;
}

void HeadModel::scale(const glm::dvec3& f) {
  THEAD_ASSERT(f.x > 0 && f.y > 0 && f.z > 0, "scale factors must be positive");
  for (auto& p : parts)
    for (auto& v : p.vertices) v *= f;
  for (auto& l : landmarks) l.position *= f;
}

HeadModel HeadModel::scaledTo(double eyeSpanMm, double eyeMouthMm) const {
  THEAD_ASSERT(eyeSpanMm > 0 && eyeMouthMm > 0, "sizes must be positive");
  glm::dvec3 lo = landmarkPosition(landmarks::kEyeLeftOuter), ro = landmarkPosition(landmarks::kEyeRightOuter);
  glm::dvec3 ml = landmarkPosition(landmarks::kMouthLeft), mr = landmarkPosition(landmarks::kMouthRight);
  double span = std::abs(lo.x - ro.x);
  double drop = std::abs(0.5 * (lo.y + ro.y) - 0.5 * (ml.y + mr.y));
  double sx = eyeSpanMm / span, sy = eyeMouthMm / drop;
  HeadModel m = *this;
  m.scale({sx, sy, 0.5 * (sx + sy)});
  return m;
}

std::string HeadModel::describeJson() const {
  using nlohmann::ordered_json;
  ordered_json j;
  j["format"] = "thead-head-model";
  j["version"] = kVersion;
  j["name"] = name;
  j["units"] = units;
  j["axes"] = "x: the talent's left (viewer's right), y: up, z: out of the face towards the viewer";
  ordered_json ps = ordered_json::array();
  for (const auto& p : parts) {
    ordered_json o;
    o["name"] = p.name;
    o["parent"] = p.parent;
    o["role"] = p.role;
    o["file"] = p.name + ".obj";
    o["vertices"] = p.vertices.size();
    o["faces"] = p.faces.size();
    o["quads"] = p.quadCount();
    if (p.grid) o["grid"] = {{"rings", p.grid->rings}, {"segments", p.grid->segments}, {"opening", p.closedOpening}};
    glm::dvec3 lo(1e300), hi(-1e300);
    for (const auto& v : p.vertices) lo = glm::min(lo, v), hi = glm::max(hi, v);
    auto r1 = [](double v) { return std::round(v * 10) / 10; };
    o["bounds_mm"] = {{r1(lo.x), r1(lo.y), r1(lo.z)}, {r1(hi.x), r1(hi.y), r1(hi.z)}};
    ps.push_back(o);
  }
  j["parts"] = ps;
  ordered_json ls = ordered_json::array();
  for (const auto& l : landmarks) {
    ordered_json o;
    o["name"] = l.name;
    o["part"] = l.part;
    auto r3 = [](double v) { return std::round(v * 1000) / 1000; };
    o["position_mm"] = {r3(l.position.x), r3(l.position.y), r3(l.position.z)};
    if (l.vertex >= 0) o["vertex"] = l.vertex;
    o["description"] = l.description;
    ls.push_back(o);
  }
  j["landmarks"] = ls;
  return j.dump(2) + "\n";
}

}  // namespace thead::core
