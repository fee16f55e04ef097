// The training checked on itself: the marked frames analysed, the colour rectangles against the
// classes they should not hold.
#include "thead/analysis/TrainingCheck.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include <glm/geometric.hpp>

#include "thead/base/Error.h"

namespace thead::core {

std::string MarkedFrameCheck::summary() const {
  char b[300];
  int n = std::isfinite(worstErrorPx)
              ? std::snprintf(b, sizeof b, "%s %lld: %s, worst point %s %.1f px from its mark", sentence.c_str(),
                              static_cast<long long>(frame), found ? "found" : "NOT found",
                              worstPoint.empty() ? "-" : worstPoint.c_str(), worstErrorPx)
              : std::snprintf(b, sizeof b, "%s %lld: %s, %s not measured (lost)", sentence.c_str(),
                              static_cast<long long>(frame), found ? "found" : "NOT found", worstPoint.c_str());
  if (std::isfinite(openingErrorPx) && n > 0 && n < static_cast<int>(sizeof b))
    std::snprintf(b + n, sizeof b - n, ", lip opening %+.1f px against the marks", openingErrorPx);
  return b;
}

bool TrainingCheckOptions::isValid(std::string* why) const {
  if (!(pointTolerancePx > 0) || !(foreignShare > 0 && foreignShare < 1)) {
    if (why) *why = "training check: the point tolerance must be positive and the foreign share within 0..1";
    return false;
  }
  return true;
}

namespace {

std::string frameName(const std::string& sentence, int64_t frame) {
  return sentence + " frame " + std::to_string(frame);
}

std::string offList(const MarkedFrameCheck& c) {
  std::string out;
  char buf[80];
  for (const auto& [name, e] : c.off) {
    if (std::isfinite(e))
      std::snprintf(buf, sizeof buf, "%s%s %.1f px", out.empty() ? "" : ", ", name.c_str(), e);
    else
      std::snprintf(buf, sizeof buf, "%s%s not measured", out.empty() ? "" : ", ", name.c_str());
    out += buf;
  }
  return out;
}

MarkedFrameCheck checkMarkedFrame(const AnalysisTraining::MarkedFrame& m, const FaceModel& model,
                                  const CameraIntrinsics& camera, double tolerance) {
  MarkedFrameCheck c;
  c.sentence = m.sentence, c.frame = m.frame;
  const FaceFrame f = analyzeFrame(m.image, model, camera, nullptr);
  c.found = f.found, c.flags = f.flags;
  c.openingErrorPx = NAN;
  const auto& names = analysisPointNames();
  std::map<std::string, glm::dvec2> marked(m.points.begin(), m.points.end());
  for (size_t i = 0; i < names.size() && i < f.points.size(); ++i) {
    auto it = marked.find(names[i]);
    if (it == marked.end()) continue;
    const double e = std::isnan(f.points[i].x) ? INFINITY : glm::length(f.points[i] - it->second);
    if (e >= tolerance) ++c.pointsOff, c.off.push_back({names[i], e});
    if (e > c.worstErrorPx || c.worstPoint.empty()) c.worstErrorPx = e, c.worstPoint = names[i];
  }
  if (marked.count("upper-lip") && marked.count("lower-lip"))
    c.openingErrorPx = f.mouthHeightPx - (marked["lower-lip"].y - marked["upper-lip"].y);
  return c;
}

/// The share of a rectangle's pixels inside a class's boxes.
double shareIn(const ColourClass& c, const cv::Mat& image, const cv::Rect& r) {
  const cv::Rect in = r & cv::Rect(0, 0, image.cols, image.rows);
  if (in.area() == 0 || c.boxes.empty()) return 0;
  int n = 0;
  for (int y = in.y; y < in.y + in.height; ++y)
    for (int x = in.x; x < in.x + in.width; ++x) n += c.contains(image.at<cv::Vec3b>(y, x));
  return static_cast<double>(n) / in.area();
}

}  // namespace

TrainingCheckReport checkTraining(const AnalysisTraining& training, const FaceModel& model,
                                  const CameraIntrinsics& camera, const TrainingCheckOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  TrainingCheckReport r;
  char line[400];
  for (const auto& m : training.frames) {
    if (m.image.empty()) continue;
    MarkedFrameCheck c = checkMarkedFrame(m, model, camera, o.pointTolerancePx);
    if (!c.found) {
      std::snprintf(line, sizeof line,
                    "%s: the analysis does not find the face on the marked frame itself (flags %u): check the marks "
                    "and the colour rectangles of this frame",
                    frameName(m.sentence, m.frame).c_str(), c.flags);
      r.findings.push_back(line);
    } else if (c.pointsOff > 0) {
      std::snprintf(line, sizeof line,
                    "%s: %d point(s) land %.1f px or more from their marks (%s): check those marks, and that the %s "
                    "rectangle holds only that colour",
                    frameName(m.sentence, m.frame).c_str(), c.pointsOff, o.pointTolerancePx, offList(c).c_str(),
                    c.worstPoint.find("mouth") == 0 || c.worstPoint.find("lip") != std::string::npos ? "lips" : "skin");
      r.findings.push_back(line);
    }
    r.frames.push_back(c);
  }
  // The classes against each other's samples: skin samples inside the lip boxes mean a lip
  // rectangle took skin (or a skin one lip), and so on.
  const std::vector<std::tuple<const char*, const std::vector<cv::Vec3b>*, const char*, const ColourClass*>> pairs{
      {"skin", &training.skin, "lips", &model.lips},
      {"lips", &training.lips, "skin", &model.skin},
      {"skin", &training.skin, "hair", &model.hair},
      {"hair", &training.hair, "skin", &model.skin}};
  for (const auto& [sampleName, samples, className, cls] : pairs) {
    if (samples->empty() || cls->boxes.empty()) continue;
    int in = 0;
    for (const auto& c : *samples) in += cls->contains(c);
    const double share = static_cast<double>(in) / static_cast<double>(samples->size());
    if (share < o.foreignShare) continue;
    std::snprintf(line, sizeof line,
                  "the %s and %s colours do not separate: %.0f%% of the %s samples fall in the %s boxes; a %s or %s "
                  "rectangle holds the other colour (draw each well inside its region)",
                  sampleName, className, 100 * share, sampleName, className, sampleName, className);
    r.findings.push_back(line);
  }
  // The colour rectangles, on the marked frame they were drawn on.
  const std::map<std::string, const ColourClass*> classes{
      {"skin", &model.skin}, {"lips", &model.lips}, {"hair", &model.hair}};
  for (const auto& reg : training.regions) {
    const AnalysisTraining::MarkedFrame* on = nullptr;
    for (const auto& m : training.frames)
      if (m.sentence == reg.sentence && m.frame == reg.frame && !m.image.empty()) on = &m;
    auto own = classes.find(reg.colourClass);
    if (!on || own == classes.end()) continue;
    ColourRegionCheck c;
    c.region = reg;
    c.ownShare = shareIn(*own->second, on->image, reg.rect);
    for (const auto& [name, cls] : classes) {
      if (name == reg.colourClass || (reg.colourClass != "skin" && name != "skin")) continue;
      const double s = shareIn(*cls, on->image, reg.rect);
      if (s > c.foreignShare) c.foreignShare = s, c.other = name;
    }
    if (c.foreignShare < o.foreignShare && c.ownShare > 1 - o.foreignShare) continue;
    std::snprintf(
        line, sizeof line,
        "the %s rectangle [%d, %d, %d, %d] on %s: %.0f%% of its pixels are %s, %.0f%% %s: draw it well inside "
        "the %s, away from its edge",
        reg.colourClass.c_str(), reg.rect.x, reg.rect.y, reg.rect.width, reg.rect.height,
        frameName(reg.sentence, reg.frame).c_str(), 100 * c.foreignShare,
        c.other.empty() ? "of another class" : c.other.c_str(), 100 * c.ownShare, reg.colourClass.c_str(),
        reg.colourClass == "lips" ? "lip" : reg.colourClass.c_str());
    r.findings.push_back(line);
    r.regions.push_back(c);
  }
  return r;
}

}  // namespace thead::core
