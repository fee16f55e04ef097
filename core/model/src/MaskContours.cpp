#include "thead/model/MaskContours.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {

bool insidePolygon(const std::vector<glm::dvec2>& poly, glm::dvec2 p) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

/// A contour between two rings of a ring part, the fraction t of the way from ringA to ringB:
/// tSide at the corners and above them, going to tDown straight down (by the sine of the
/// segment's angle), so that a mask can reach further down, past the chin, than to the sides.
std::vector<glm::dvec2> ringBetween(const HeadPart& part, int ringA, int ringB, double tSide, double tDown) {
  std::vector<glm::dvec2> out;
  const RingGrid& g = *part.grid;
  for (int s = 0; s < g.segments; ++s) {
    const double sine = std::sin(2 * 3.14159265358979323846 * s / g.segments);
    const double t = sine >= 0 ? tSide : tSide + (tDown - tSide) * -sine;
    const glm::dvec3& a = part.vertices[g.vertex(ringA, s)];
    const glm::dvec3& b = part.vertices[g.vertex(ringB, s)];
    out.emplace_back(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
  }
  return out;
}

nlohmann::json polygonJson(const std::vector<glm::dvec2>& poly) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : poly) a.push_back({std::round(p.x * 1000) / 1000, std::round(p.y * 1000) / 1000});
  return a;
}

}  // namespace

std::vector<glm::dvec2> closedSmoothCurve(const std::vector<glm::dvec2>& p, int steps) {
  const size_t n = p.size();
  if (n < 3 || steps < 1) return p;
  // Centripetal parameterization (alpha = 1/2): knots spaced by the square root of the chord.
  auto knot = [](glm::dvec2 a, glm::dvec2 b) { return std::max(1e-9, std::sqrt(glm::length(b - a))); };
  std::vector<glm::dvec2> out;
  out.reserve(n * static_cast<size_t>(steps));
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec2 p0 = p[(i + n - 1) % n], p1 = p[i], p2 = p[(i + 1) % n], p3 = p[(i + 2) % n];
    const double t0 = 0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    for (int k = 0; k < steps; ++k) {
      const double t = t1 + (t2 - t1) * k / steps;  // Barry and Goldman's pyramid
      const glm::dvec2 a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
      const glm::dvec2 a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
      const glm::dvec2 a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
      const glm::dvec2 b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
      const glm::dvec2 b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
      out.push_back(((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1));
    }
  }
  return out;
}

std::vector<glm::dvec2> PartContours::innerCurve() const {
  return smooth ? closedSmoothCurve(inner, kCurveSteps) : inner;
}

std::vector<glm::dvec2> PartContours::outerCurve() const {
  return smooth ? closedSmoothCurve(outer, kCurveSteps) : outer;
}

const PartContours* MaskContours::find(const std::string& part) const {
  auto it = parts.find(part);
  return it == parts.end() ? nullptr : &it->second;
}

std::optional<std::string> MaskContours::problem() const {
  for (const auto& [name, c] : parts) {
    if (c.inner.size() < 3 || c.outer.size() < 3)
      return "the mask contours of \"" + name + "\" need at least 3 points each";
    const std::vector<glm::dvec2> outer = c.outerCurve();
    for (const auto& p : c.innerCurve())
      if (!insidePolygon(outer, p)) return "an inner-contour point of \"" + name + "\" lies outside its outer contour";
  }
  return std::nullopt;
}

MaskContours defaultMaskContours(const HeadModel& model) {
  MaskContours m;
  if (const HeadPart* mouth = model.part(parts::kMouth); mouth && mouth->grid && mouth->grid->rings >= 4) {
    const int last = mouth->grid->rings - 1;
    // Opaque over the lips, cheeks and chin down into the neck below a dropped jaw's chin (on the
    // generic head 57 mm below the mouth centre), fading out at 68 mm: the blend falls on the
    // smooth cheeks and neck, and the chin's outline always comes with the sample (Fig. 2.4).
    m.parts[parts::kMouth] = {ringBetween(*mouth, last - 1, last, 0.25, 0.64),
                              ringBetween(*mouth, last - 1, last, 0.8, 0.905)};
  }
  for (const char* eye : {parts::kEyeLeft, parts::kEyeRight}) {
    const HeadPart* p = model.part(eye);
    if (!p || !p->grid || p->grid->rings < 4) continue;
    const int last = p->grid->rings - 1;
    m.parts[eye] = {ringBetween(*p, last - 1, last, 0.0, 0.0), ringBetween(*p, last - 1, last, 0.8, 0.8)};
  }
  return m;
}

void writeMaskContours(const MaskContours& contours, const std::filesystem::path& path) {
  nlohmann::ordered_json j;
  j["format"] = "thead-mask-contours";
  bool anySmooth = false;
  for (const auto& [name, c] : contours.parts) anySmooth = anySmooth || c.smooth;
  j["version"] = anySmooth ? MaskContours::kVersion : 1;  // polygons only: readable by version-1 readers
  j["units"] = "mm, head frame (x towards the talent's left, y up), frontal view";
  nlohmann::ordered_json parts = nlohmann::ordered_json::object();
  for (const auto& [name, c] : contours.parts) {
    parts[name] = {{"inner", polygonJson(c.inner)}, {"outer", polygonJson(c.outer)}};
    if (c.smooth) parts[name]["curve"] = "smooth";
  }
  j["parts"] = parts;
  writeTextFile(path, j.dump(2) + "\n");
}

MaskContours readMaskContours(const std::filesystem::path& path) {
  MaskContours m;
  try {
    auto j = nlohmann::json::parse(readTextFile(path).utf8);
    if (!jsonFormatIs(j, "thead-mask-contours")) throw DataError("not a mask-contour file", ErrorContext::inFile(path));
    int v = jsonWholeOr<int>(j, "version", 0);
    if (v > MaskContours::kVersion)
      throw DataError("mask contours of version " + std::to_string(v) + "; this program reads up to version " +
                          std::to_string(MaskContours::kVersion),
                      ErrorContext::inFile(path));
    for (const auto& [name, c] : j.at("parts").items()) {
      PartContours pc;
      for (const auto& p : c.at("inner")) pc.inner.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
      for (const auto& p : c.at("outer")) pc.outer.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
      const std::string curve = c.value("curve", "polygon");
      if (curve != "polygon" && curve != "smooth")
        throw DataError("the contours of \"" + name + "\" have curve \"" + curve + "\" (polygon or smooth)",
                        ErrorContext::inFile(path));
      pc.smooth = curve == "smooth";
      m.parts[name] = std::move(pc);
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed mask contours: ") + e.what(), ErrorContext::inFile(path));
  }
  if (auto p = m.problem()) throw DataError(*p, ErrorContext::inFile(path));
  return m;
}

}  // namespace thead::core
