#include "thead/model/MaskContours.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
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

const PartContours* MaskContours::find(const std::string& part) const {
  auto it = parts.find(part);
  return it == parts.end() ? nullptr : &it->second;
}

std::optional<std::string> MaskContours::problem() const {
  for (const auto& [name, c] : parts) {
    if (c.inner.size() < 3 || c.outer.size() < 3)
      return "the mask contours of \"" + name + "\" need at least 3 points each";
    for (const auto& p : c.inner)
      if (!insidePolygon(c.outer, p))
        return "an inner-contour point of \"" + name + "\" lies outside its outer contour";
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
  j["version"] = MaskContours::kVersion;
  j["units"] = "mm, head frame (x towards the talent's left, y up), frontal view";
  nlohmann::ordered_json parts = nlohmann::ordered_json::object();
  for (const auto& [name, c] : contours.parts)
    parts[name] = {{"inner", polygonJson(c.inner)}, {"outer", polygonJson(c.outer)}};
  j["parts"] = parts;
  writeTextFile(path, j.dump(2) + "\n");
}

MaskContours readMaskContours(const std::filesystem::path& path) {
  MaskContours m;
  try {
    auto j = nlohmann::json::parse(readTextFile(path).utf8);
    if (j.value("format", "") != "thead-mask-contours")
      throw DataError("not a mask-contour file", ErrorContext::inFile(path));
    int v = j.value("version", 0);
    if (v > MaskContours::kVersion)
      throw DataError("mask contours of version " + std::to_string(v) + "; this program reads up to version " +
                          std::to_string(MaskContours::kVersion),
                      ErrorContext::inFile(path));
    for (const auto& [name, c] : j.at("parts").items()) {
      PartContours pc;
      for (const auto& p : c.at("inner")) pc.inner.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
      for (const auto& p : c.at("outer")) pc.outer.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
      m.parts[name] = std::move(pc);
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed mask contours: ") + e.what(), ErrorContext::inFile(path));
  }
  if (auto p = m.problem()) throw DataError(*p, ErrorContext::inFile(path));
  return m;
}

}  // namespace thead::core
