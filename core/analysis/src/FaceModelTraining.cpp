// The training file and the face model learnt from it: colour classes, the person's layout,
// the kernels of the marked frames, the shape filter's parameters.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <map>
#include <mutex>
#include <numeric>
#include <set>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "AnalysisImage.h"
#include "LipOpening.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {

using detail::quantile;

namespace {

/// Where a kernel of a feature point is cut: a square of half the inner eye-corner distance d,
/// centred on the point -- except at the eye and mouth corners, where it lies beside the
/// corner, moved outward (away from the eye's or the mouth's centre) by kEyeCornerKernelShift
/// and kMouthCornerKernelShift of its half-size. Beyond the thesis: a kernel centred on an eye
/// corner holds a quarter of the eye, whose iris moves with the gaze and whose lids close in a
/// blink; one on a mouth corner holds the opening, which changes with every phone. Outside,
/// the lid lines and the lip line meet the skin the same way whatever the eye or mouth does.
/// (docs/analysis.md gives what it gained on the talent and on GRID s1.)
constexpr double kEyeCornerKernelShift = 1.0;
constexpr double kMouthCornerKernelShift = 0.7;

cv::Rect kernelRectFor(const std::string& name, glm::dvec2 p, double innerEyeDistancePx) {
  const int half = std::max(4, static_cast<int>(std::lround(0.25 * innerEyeDistancePx)));
  // The talent's left is the viewer's right (+x).
  const bool left = name.find("left") != std::string::npos;
  double shift = 0;
  if (name.rfind("eye-", 0) == 0) {
    const bool outer = name.find("outer") != std::string::npos;
    shift = (left == outer ? 1 : -1) * kEyeCornerKernelShift * half;
  } else if (name == "mouth-left" || name == "mouth-right") {
    shift = (left ? 1 : -1) * kMouthCornerKernelShift * half;
  }
  const int x0 = static_cast<int>(std::lround(p.x + shift)) - half, y0 = static_cast<int>(std::lround(p.y)) - half;
  return {x0, y0, 2 * half + 1, 2 * half + 1};
}

}  // namespace

cv::Rect FaceModel::kernelRect(const std::string& name, glm::dvec2 p) const {
  return kernelRectFor(name, p, innerEyeDistancePx);
}

void AnalysisTraining::write(const std::filesystem::path& path) const {
  nlohmann::ordered_json j;
  j["format"] = "thead-analysis-training";
  j["version"] = 1;
  auto colours = [](const std::vector<cv::Vec3b>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : v) a.push_back({c[0], c[1], c[2]});
    return a;
  };
  j["colours_bgr"] = {{"skin", colours(skin)}, {"lips", colours(lips)}, {"hair", colours(hair)}};
  nlohmann::ordered_json rs = nlohmann::ordered_json::array();
  for (const auto& r : regions)
    rs.push_back({{"class", r.colourClass},
                  {"sentence", r.sentence},
                  {"frame", r.frame},
                  {"rect", {r.rect.x, r.rect.y, r.rect.width, r.rect.height}}});
  j["colour_regions"] = rs;
  nlohmann::ordered_json fs = nlohmann::ordered_json::array();
  for (const auto& f : frames) {
    nlohmann::ordered_json o;
    o["sentence"] = f.sentence;
    o["frame"] = f.frame;
    nlohmann::ordered_json pts;
    for (const auto& [n, p] : f.points) pts[n] = {std::round(p.x * 1000) / 1000, std::round(p.y * 1000) / 1000};
    o["points"] = pts;
    fs.push_back(o);
  }
  j["frames"] = fs;
  writeTextFile(path, j.dump(1) + "\n");
}

AnalysisTraining AnalysisTraining::read(const std::filesystem::path& path) {
  AnalysisTraining t;
  try {
    auto j = nlohmann::json::parse(readTextFile(path).utf8);
    if (!jsonFormatIs(j, "thead-analysis-training"))
      throw DataError("not an analysis training file", ErrorContext::inFile(path));
    if (jsonWhole<int>(j.at("version")) != 1)
      throw DataError("training file of version " + std::to_string(jsonWhole<int>(j.at("version"))) +
                          "; this program reads version 1",
                      ErrorContext::inFile(path));
    auto colours = [&](const char* name, std::vector<cv::Vec3b>& out) {
      for (const auto& c : j.at("colours_bgr").at(name))
        out.emplace_back(static_cast<uchar>(jsonWhole<int>(c.at(0))), static_cast<uchar>(jsonWhole<int>(c.at(1))),
                         static_cast<uchar>(jsonWhole<int>(c.at(2))));
    };
    if (j.contains("colours_bgr")) {
      colours("skin", t.skin);
      colours("lips", t.lips);
      colours("hair", t.hair);
    }
    if (j.contains("colour_regions"))
      for (const auto& o : j.at("colour_regions")) {
        ColourRegion r;
        r.colourClass = o.at("class").get<std::string>();
        if (r.colourClass != "skin" && r.colourClass != "lips" && r.colourClass != "hair")
          throw DataError("colour region of unknown class \"" + r.colourClass + "\" (skin, lips or hair)",
                          ErrorContext::inFile(path));
        r.sentence = o.at("sentence").get<std::string>();
        r.frame = jsonWhole<int64_t>(o.at("frame"));
        auto a = o.at("rect");
        r.rect = {jsonWhole<int>(a.at(0)), jsonWhole<int>(a.at(1)), jsonWhole<int>(a.at(2)), jsonWhole<int>(a.at(3))};
        t.regions.push_back(r);
      }
    for (const auto& o : j.at("frames")) {
      MarkedFrame f;
      f.sentence = o.value("sentence", "");
      f.frame = jsonWholeOr<int>(o, "frame", 0);
      for (const auto& [n, p] : o.at("points").items())
        f.points.push_back({n, {p.at(0).get<double>(), p.at(1).get<double>()}});
      t.frames.push_back(std::move(f));
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed training file: ") + e.what(), ErrorContext::inFile(path));
  }
  return t;
}

void AnalysisTraining::sampleRegions(const Session& session) {
  for (const auto& r : regions) {
    const Sentence* s = session.find(r.sentence);
    if (!s)
      throw DataError("the training file samples colours in sentence \"" + r.sentence + "\", which the session lacks");
    auto reader = VideoReader::open(session.resolve(s->video));
    cv::Mat img = reader->frame(r.frame);
    cv::Rect in = r.rect & cv::Rect(0, 0, img.cols, img.rows);
    if (in.area() == 0) throw DataError("colour region outside the frame of " + r.sentence);
    auto& out = r.colourClass == "skin" ? skin : r.colourClass == "lips" ? lips : hair;
    for (int y = in.y; y < in.y + in.height; ++y)
      for (int x = in.x; x < in.x + in.width; ++x) out.push_back(img.at<cv::Vec3b>(y, x));
  }
  for (auto& f : frames) {
    const Sentence* s = session.find(f.sentence);
    if (!s)
      throw DataError("the training file marks a frame of sentence \"" + f.sentence + "\", which the session lacks");
    f.image = VideoReader::open(session.resolve(s->video))->frame(f.frame).clone();
  }
}

const std::vector<std::string>& poseFeatures() {
  static const std::vector<std::string> f{"eye-left-outer",  "eye-left-inner", "eye-right-inner",
                                          "eye-right-outer", "nostril-left",   "nostril-right"};
  return f;
}

const std::vector<std::string>& analysisPointNames() {
  static const std::vector<std::string> n{"eye-left-outer",  "eye-left-inner",  "eye-right-inner",  "eye-right-outer",
                                          "nostril-left",    "nostril-right",   "mouth-left",       "mouth-right",
                                          "upper-lip",       "lower-lip",       "upper-lip-outer",  "lower-lip-outer",
                                          "brow-left-inner", "brow-left-outer", "brow-right-inner", "brow-right-outer"};
  return n;
}

glm::dvec3 skinReference(const cv::Mat& bgr, const std::vector<glm::dvec2>& pts) {
  const glm::dvec3 none(std::nan(""));
  if (bgr.empty() || pts.size() != 6) return none;
  for (const auto& p : pts)
    if (std::isnan(p.x) || std::isnan(p.y)) return none;
  const double d = glm::length(pts[1] - pts[2]);
  if (!(d > 4)) return none;
  glm::dvec2 u = (pts[0] - pts[3]) / std::max(1e-9, glm::length(pts[0] - pts[3]));  // towards the left outer corner
  glm::dvec2 v(-u.y, u.x);                                                          // down the face
  if (glm::dot(v, 0.5 * (pts[4] + pts[5]) - 0.5 * (pts[1] + pts[2])) < 0) v = -v;
  const int half = std::max(2, static_cast<int>(std::lround(0.15 * d)));
  std::array<std::vector<double>, 3> ch;
  for (int side = 0; side < 2; ++side) {
    glm::dvec2 c = (side == 0 ? pts[0] - 0.15 * d * u : pts[3] + 0.15 * d * u) + 0.9 * d * v;
    cv::Rect r(static_cast<int>(std::lround(c.x)) - half, static_cast<int>(std::lround(c.y)) - half, 2 * half + 1,
               2 * half + 1);
    if ((r & cv::Rect(0, 0, bgr.cols, bgr.rows)) != r) return none;
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) {
        const auto& px = bgr.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) ch[k].push_back(px[k]);
      }
  }
  return {quantile(ch[0], 0.5), quantile(ch[1], 0.5), quantile(ch[2], 0.5)};
}

namespace {

/// The inner lip edges as marked against measureLipOpening on the marked frames whose mouth is
/// marked open by at least kMinMarkedOpeningPx, at the marked corners' midline: the median of
/// marked - measured opening, halved (a shift of each edge), within +-kMaxLipEdgeOffsetPx; 0
/// without such a frame.
constexpr double kMinMarkedOpeningPx = 1.5;
constexpr double kMaxLipEdgeOffsetPx = 1.0;
double lipEdgeOffset(const AnalysisTraining& t) {
  std::vector<double> diffs;
  for (const auto& f : t.frames) {
    if (f.image.empty()) continue;
    std::map<std::string, glm::dvec2> p(f.points.begin(), f.points.end());
    if (!p.count("mouth-left") || !p.count("mouth-right") || !p.count("upper-lip") || !p.count("lower-lip")) continue;
    const double marked = p["lower-lip"].y - p["upper-lip"].y;
    if (marked < kMinMarkedOpeningPx) continue;
    const glm::dvec2 l = p["mouth-right"], r = p["mouth-left"];
    const detail::LipOpening o = detail::measureLipOpening(f.image, static_cast<int>(std::lround(0.5 * (l.x + r.x))),
                                                           0.5 * (l.y + r.y), glm::length(r - l));
    if (o.valid && o.openingPx > 0) diffs.push_back(marked - o.openingPx);
  }
  // At most kMaxLipEdgeOffsetPx: one marked frame (often all there is) measured wrong must not
  // move every edge of the session far.
  return diffs.empty() ? 0.0 : std::clamp(0.5 * quantile(diffs, 0.5), -kMaxLipEdgeOffsetPx, kMaxLipEdgeOffsetPx);
}

}  // namespace

FaceModel FaceModel::train(const AnalysisTraining& t, const std::vector<glm::dvec3>& posePoints) {
  if (posePoints.size() != 6) throw DataError("the face model needs the 3D positions of the six pose features");
  FaceModel m;
  m.skin = ColourClass::learn("skin", t.skin);
  m.lips = ColourClass::learn("lips", t.lips);
  m.hair = t.hair.size() >= 5 ? ColourClass::learn("hair", t.hair) : [] {
    ColourClass none;
    none.name = "hair";
    return none;
  }();
  m.posePoints = posePoints;
  std::map<std::string, std::pair<glm::dvec2, int>> acc;
  double dsum = 0;
  int used = 0;
  for (const auto& f : t.frames) {
    std::map<std::string, glm::dvec2> p(f.points.begin(), f.points.end());
    if (!p.count("eye-left-inner") || !p.count("eye-right-inner")) continue;
    glm::dvec2 mid = 0.5 * (p["eye-left-inner"] + p["eye-right-inner"]);
    double d = glm::length(p["eye-left-inner"] - p["eye-right-inner"]);
    if (d < 2) continue;
    dsum += d, ++used;
    for (const auto& [n, q] : p) {
      auto& a = acc[n];
      a.first += (q - mid) / d;
      ++a.second;
    }
  }
  if (!used) throw DataError("the training file marks no frame with both inner eye corners");
  m.innerEyeDistancePx = dsum / used;
  for (const auto& [n, a] : acc) m.layout.push_back({n, a.first / static_cast<double>(a.second)});
  // The person's head model: when the given 3D pose points (the generic model) do not fit the
  // marked frames (POSIT reprojection over 1 px), their x and y are taken from the marked
  // frames instead -- assumed frontal, scaled to the generic outer eye span, depth kept.
  {
    const auto& pf = poseFeatures();
    double worst = 0;
    std::vector<std::vector<glm::dvec2>> marked;
    for (const auto& f : t.frames) {
      std::map<std::string, glm::dvec2> p(f.points.begin(), f.points.end());
      std::vector<glm::dvec2> img;
      for (const auto& n : pf)
        if (p.count(n)) img.push_back(p[n]);
      if (img.size() != pf.size()) continue;
      marked.push_back(img);
      worst = std::max(
          worst, estimatePosePosit(m.posePoints, img, CameraIntrinsics::withFieldOfView(640, 480, 26)).rmsErrorPx);
    }
    if (!marked.empty() && worst > 1.0) {
      const double modelSpan = std::abs(m.posePoints[0].x - m.posePoints[3].x);
      glm::dvec3 centre(0.0);
      for (const auto& q : m.posePoints) centre += q / 6.0;
      std::vector<glm::dvec2> avg(pf.size(), glm::dvec2(0.0));
      for (const auto& img : marked) {
        glm::dvec2 c(0.0);
        for (const auto& q : img) c += q / 6.0;
        double k = modelSpan / glm::length(img[0] - img[3]);
        for (size_t i = 0; i < pf.size(); ++i)
          avg[i] += glm::dvec2(img[i].x - c.x, -(img[i].y - c.y)) * k / static_cast<double>(marked.size());
      }
      for (size_t i = 0; i < pf.size(); ++i) {
        m.posePoints[i].x = centre.x + avg[i].x;
        m.posePoints[i].y = centre.y + avg[i].y;
      }
      m.personalized = true;
    }
  }
  // The skin under the training light (the white balance of other sentences is set to it).
  {
    std::array<std::vector<double>, 3> ch;
    for (const auto& f : t.frames) {
      std::map<std::string, glm::dvec2> p(f.points.begin(), f.points.end());
      std::vector<glm::dvec2> img;
      for (const auto& n : poseFeatures())
        if (p.count(n)) img.push_back(p[n]);
      glm::dvec3 ref = skinReference(f.image, img);
      if (std::isnan(ref.x)) continue;
      for (int k = 0; k < 3; ++k) ch[k].push_back(ref[k]);
    }
    if (!ch[0].empty()) m.skinReferenceBgr = {quantile(ch[0], 0.5), quantile(ch[1], 0.5), quantile(ch[2], 0.5)};
  }
  // The shape/texture filter's five parameters, tuned on the marked frames with images.
  {
    std::vector<cv::Mat> imgs;
    std::vector<std::vector<std::pair<std::string, glm::dvec2>>> pts;
    for (const auto& f : t.frames)
      if (!f.image.empty() && markedElements(f.points).size() == 5) imgs.push_back(f.image), pts.push_back(f.points);
    if (!imgs.empty()) m.shapeScan = tuneShapeFilter(imgs, pts, m.innerEyeDistancePx);
  }
  m.lipEdgeOffsetPx = lipEdgeOffset(t);
  // Kernels: a square of half the inner eye-corner distance at each marked point (beside the
  // eye and mouth corners, see kernelRect).
  for (const auto& f : t.frames) {
    if (f.image.empty()) continue;
    cv::Mat grey, fl;
    cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(fl, CV_32F);
    for (const auto& [n, p] : f.points) {
      cv::Rect r = m.kernelRect(n, p);
      if ((r & cv::Rect(0, 0, fl.cols, fl.rows)) != r) continue;
      const int x0 = r.x, y0 = r.y;
      m.kernels.push_back({n, fl(r).clone(), p - glm::dvec2(x0, y0)});
    }
  }
  return m;
}

glm::dvec2 FaceModel::expected(const std::string& name, glm::dvec2 mid, double d) const {
  for (const auto& [n, p] : layout)
    if (n == name) return mid + d * p;
  return mid;
}

}  // namespace thead::core
