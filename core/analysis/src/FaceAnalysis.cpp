#include "thead/analysis/FaceAnalysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <map>
#include <numeric>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {
namespace {

/// A connected region of a binary image.
struct Blob {
  cv::Rect box;
  int area = 0;
  glm::dvec2 centroid{0.0};
  int label = 0;
};

std::vector<Blob> blobs(const cv::Mat& mask, cv::Mat& labels, int minArea) {
  cv::Mat stats, cents;
  int n = cv::connectedComponentsWithStats(mask, labels, stats, cents, 8, CV_32S);
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    Blob b;
    b.box = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
             stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    b.area = stats.at<int>(i, cv::CC_STAT_AREA);
    b.centroid = {cents.at<double>(i, 0), cents.at<double>(i, 1)};
    b.label = i;
    if (b.area >= minArea) out.push_back(b);
  }
  return out;
}

/// The leftmost and rightmost points of a blob: the extreme columns, at the mean row of the
/// blob's pixels in them.
std::pair<glm::dvec2, glm::dvec2> extremes(const cv::Mat& labels, const Blob& b) {
  auto column = [&](int x) {
    double sum = 0;
    int n = 0;
    for (int y = b.box.y; y < b.box.y + b.box.height; ++y)
      if (labels.at<int>(y, x) == b.label) sum += y, ++n;
    return n ? sum / n : b.centroid.y;
  };
  int x0 = b.box.x, x1 = b.box.x + b.box.width - 1;
  // Half a pixel beyond the last covered pixel centre: the contour passes between pixels.
  return {{x0 - 0.5, column(x0)}, {x1 + 0.5, column(x1)}};
}

double circularMean(const std::vector<double>& deg) {
  double sx = 0, sy = 0;
  for (double d : deg) sx += std::cos(d * 3.14159265358979323846 / 180), sy += std::sin(d * 3.14159265358979323846 / 180);
  double m = std::atan2(sy, sx) * 180 / 3.14159265358979323846;
  return m < 0 ? m + 360 : m;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

/// Where a kernel of a feature point is cut: a square of half the inner eye-corner distance d,
/// centred on the point -- except at the eye and mouth corners, where it lies beside the
/// corner, moved outward (away from the eye's or the mouth's centre) by kEyeCornerKernelShift
/// and kMouthCornerKernelShift of its half-size. Beyond the thesis: a kernel centred on an eye
/// corner holds a quarter of the eye, whose iris moves with the gaze and whose lids close in a
/// blink; one on a mouth corner holds the opening, which changes with every phone. Outside,
/// the lid lines and the lip line meet the skin the same way whatever the eye or mouth does.
/// Measured on the virtual talent (known truth): the worst eye corner of a frame 0.70 -> 0.38 px
/// (median over the frames), pose 0.64 -> 0.36 degrees, mouth width 1.49 -> 0.59 px; on GRID s1
/// the frame-to-frame pose jitter's 90th percentile 0.89 -> 0.30 degrees and the mouth width's
/// 1.85 -> 0.71 px.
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

/// The largest face OpenCV's cascade (model.faceCascade) finds in a grey frame, at least a
/// third of the frame's height (the talent fills the frame); false when none or no cascade.
bool cascadeFace(const FaceModel& model, const cv::Mat& grey, cv::Rect& box) {
  if (model.faceCascade.empty()) return false;
  thread_local std::string loadedPath;
  thread_local cv::CascadeClassifier cascade;
  if (loadedPath != model.faceCascade) {
    loadedPath = model.faceCascade;
    if (!std::filesystem::exists(loadedPath) || !cascade.load(loadedPath)) cascade = cv::CascadeClassifier();
  }
  if (cascade.empty()) return false;
  std::vector<cv::Rect> found;
  const int minSide = grey.rows / 3;
  cascade.detectMultiScale(grey, found, 1.1, 3, 0, cv::Size(minSide, minSide));
  if (found.empty()) return false;
  box = *std::max_element(found.begin(), found.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.area() < b.area(); });
  return true;
}

/// Motion by frame differencing (thesis §2.6.2, "Motion Analysis"): the luminance difference
/// of two consecutive frames thresholded at kMotionThreshold, closed, its connected components
/// of at least kMotionMinArea pixels mark where large displacements occur; their bounding box,
/// widened by a fifth, is the moving head's. False when nothing moved that much or the box is
/// less than a sixth of the frame's height.
constexpr int kMotionThreshold = 20;  // grey levels
/// A frame whose face came from no colour region (tracking box, cascade, motion) is found only
/// where every pose feature's kernel matched at least this well.
constexpr double kNoColourMinNcc = 0.7;
constexpr int kMotionMinArea = 12;    // pixels

bool motionBox(const cv::Mat& previousBgr, const cv::Mat& grey, cv::Rect& box) {
  if (previousBgr.size() != grey.size() || previousBgr.type() != CV_8UC3) return false;
  cv::Mat prev, diff, moving, labels, stats, cents;
  cv::cvtColor(previousBgr, prev, cv::COLOR_BGR2GRAY);
  cv::absdiff(grey, prev, diff);
  cv::threshold(diff, moving, kMotionThreshold, 255, cv::THRESH_BINARY);
  cv::morphologyEx(moving, moving, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  const int n = cv::connectedComponentsWithStats(moving, labels, stats, cents, 8, CV_32S);
  cv::Rect all;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < kMotionMinArea) continue;
    cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
               stats.at<int>(i, cv::CC_STAT_HEIGHT));
    all = all.area() ? (all | r) : r;
  }
  if (all.height < grey.rows / 6) return false;
  const int mx = all.width / 10, my = all.height / 10;
  box = cv::Rect(all.x - mx, all.y - my, all.width + 2 * mx, all.height + 2 * my) & cv::Rect(0, 0, grey.cols, grey.rows);
  return true;
}

}  // namespace

KernelMatch matchKernel(const cv::Mat& fl, const FaceModel::Kernel& k, glm::dvec2 start, int radius) {
  KernelMatch m;
  cv::Point tl(static_cast<int>(std::lround(start.x - k.offset.x)) - radius, static_cast<int>(std::lround(start.y - k.offset.y)) - radius);
  cv::Rect area(tl.x, tl.y, k.patch.cols + 2 * radius, k.patch.rows + 2 * radius);
  if ((area & cv::Rect(0, 0, fl.cols, fl.rows)) != area) return m;
  cv::Mat res;
  cv::matchTemplate(fl(area), k.patch, res, cv::TM_CCOEFF_NORMED);
  double mx;
  cv::Point at;
  cv::minMaxLoc(res, nullptr, &mx, nullptr, &at);
  auto parabola = [](double a, double b, double c) {
    double den = a - 2 * b + c;
    return std::abs(den) < 1e-12 ? 0.0 : std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
  };
  double sx = 0, sy = 0;
  if (at.x > 0 && at.x + 1 < res.cols) sx = parabola(res.at<float>(at.y, at.x - 1), mx, res.at<float>(at.y, at.x + 1));
  if (at.y > 0 && at.y + 1 < res.rows) sy = parabola(res.at<float>(at.y - 1, at.x), mx, res.at<float>(at.y + 1, at.x));
  m.ncc = mx;
  m.point = glm::dvec2(area.x + at.x + sx, area.y + at.y + sy) + k.offset;
  return m;
}

cv::Rect FaceModel::kernelRect(const std::string& name, glm::dvec2 p) const { return kernelRectFor(name, p, innerEyeDistancePx); }

Hsl toHsl(const cv::Vec3b& bgr) {
  const double b = bgr[0] / 255.0, g = bgr[1] / 255.0, r = bgr[2] / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  Hsl c;
  c.l = (mx + mn) / 2;
  if (mx - mn < 1e-12) return c;  // grey: hue undefined (0), saturation 0
  c.s = (mx - mn) / (mx + mn > 1 ? 2 - mx - mn : mx + mn);
  const double d = mx - mn;
  double h;
  if (mx == r) h = 60 * std::fmod((g - b) / d, 6.0);
  else if (mx == g) h = 60 * ((b - r) / d + 2);
  else h = 60 * ((r - g) / d + 4);
  c.h = h < 0 ? h + 360 : h;
  return c;
}

bool HslBox::contains(const Hsl& c) const {
  bool hue = hueLo <= hueHi ? (c.h >= hueLo && c.h <= hueHi) : (c.h >= hueLo || c.h <= hueHi);
  return hue && c.s >= satLo && c.s <= satHi && c.l >= lumLo && c.l <= lumHi;
}

bool ColourClass::contains(const cv::Vec3b& bgr) const {
  Hsl c = toHsl(bgr);
  return std::any_of(boxes.begin(), boxes.end(), [&](const HslBox& b) { return b.contains(c); });
}

ColourClass ColourClass::learn(const std::string& name, const std::vector<cv::Vec3b>& samples, double margin) {
  if (samples.size() < 5) throw DataError("too few colour samples for \"" + name + "\" (" + std::to_string(samples.size()) + "; 5 or more)");
  std::vector<double> h, s, l;
  for (const auto& p : samples) {
    Hsl c = toHsl(p);
    h.push_back(c.h), s.push_back(c.s), l.push_back(c.l);
  }
  double mean = circularMean(h);
  std::vector<double> dh;  // hue around its mean, in (-180, 180]
  for (double v : h) {
    double d = std::fmod(v - mean + 540.0, 360.0) - 180.0;
    dh.push_back(d);
  }
  HslBox b;
  // Hue gets a fixed margin of 6 degrees: skin and lips differ by little more than 20.
  double lo = quantile(dh, 0.04) - 6, hi = quantile(dh, 0.96) + 6;
  b.hueLo = std::fmod(mean + lo + 720, 360.0);
  b.hueHi = std::fmod(mean + hi + 720, 360.0);
  if (hi - lo >= 360) b.hueLo = 0, b.hueHi = 360;
  b.satLo = std::max(0.0, quantile(s, 0.02) - margin);
  b.satHi = std::min(1.0, quantile(s, 0.98) + margin);
  b.lumLo = std::max(0.0, quantile(l, 0.02) - margin);
  b.lumHi = std::min(1.0, quantile(l, 0.98) + margin);
  ColourClass out;
  out.name = name;
  out.boxes = {b};
  return out;
}

cv::Mat ColourClass::mask(const cv::Mat& bgr) const {
  cv::Mat m;
  mask(bgr, m);
  return m;
}

void ColourClass::mask(const cv::Mat& bgr, cv::Mat& m) const {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "colour masks are of 8-bit BGR images");
  std::call_once(table_->once, [this] {
    table_->lut.resize(size_t{1} << 24);
    for (uint32_t c = 0; c < (1u << 24); ++c)
      table_->lut[c] = contains(cv::Vec3b(static_cast<uchar>(c & 255), static_cast<uchar>((c >> 8) & 255), static_cast<uchar>(c >> 16))) ? 255 : 0;
  });
  const uint8_t* lut = table_->lut.data();
  m.create(bgr.size(), CV_8U);
  for (int y = 0; y < bgr.rows; ++y) {
    const uchar* row = bgr.ptr<uchar>(y);
    uchar* out = m.ptr<uchar>(y);
    for (int x = 0; x < bgr.cols; ++x, row += 3) out[x] = lut[row[0] | (row[1] << 8) | (row[2] << 16)];
  }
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
    rs.push_back({{"class", r.colourClass}, {"sentence", r.sentence}, {"frame", r.frame}, {"rect", {r.rect.x, r.rect.y, r.rect.width, r.rect.height}}});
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
    if (j.value("format", "") != "thead-analysis-training") throw DataError("not an analysis training file", ErrorContext::inFile(path));
    if (j.at("version").get<int>() != 1)
      throw DataError("training file of version " + std::to_string(j.at("version").get<int>()) + "; this program reads version 1",
                      ErrorContext::inFile(path));
    auto colours = [&](const char* name, std::vector<cv::Vec3b>& out) {
      for (const auto& c : j.at("colours_bgr").at(name))
        out.emplace_back(static_cast<uchar>(c.at(0).get<int>()), static_cast<uchar>(c.at(1).get<int>()), static_cast<uchar>(c.at(2).get<int>()));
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
          throw DataError("colour region of unknown class \"" + r.colourClass + "\" (skin, lips or hair)", ErrorContext::inFile(path));
        r.sentence = o.at("sentence").get<std::string>();
        r.frame = o.at("frame").get<int64_t>();
        auto a = o.at("rect");
        r.rect = {a.at(0).get<int>(), a.at(1).get<int>(), a.at(2).get<int>(), a.at(3).get<int>()};
        t.regions.push_back(r);
      }
    for (const auto& o : j.at("frames")) {
      MarkedFrame f;
      f.sentence = o.value("sentence", "");
      f.frame = o.value("frame", 0);
      for (const auto& [n, p] : o.at("points").items()) f.points.push_back({n, {p.at(0).get<double>(), p.at(1).get<double>()}});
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
    if (!s) throw DataError("the training file samples colours in sentence \"" + r.sentence + "\", which the session lacks");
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
    if (!s) throw DataError("the training file marks a frame of sentence \"" + f.sentence + "\", which the session lacks");
    f.image = VideoReader::open(session.resolve(s->video))->frame(f.frame).clone();
  }
}

const std::vector<std::string>& poseFeatures() {
  static const std::vector<std::string> f{"eye-left-outer", "eye-left-inner", "eye-right-inner", "eye-right-outer", "nostril-left",
                                          "nostril-right"};
  return f;
}

const std::vector<std::string>& analysisPointNames() {
  static const std::vector<std::string> n{"eye-left-outer",  "eye-left-inner",  "eye-right-inner", "eye-right-outer",
                                          "nostril-left",    "nostril-right",   "mouth-left",      "mouth-right",
                                          "upper-lip",       "lower-lip",       "upper-lip-outer", "lower-lip-outer",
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
  glm::dvec2 v(-u.y, u.x);                                                              // down the face
  if (glm::dot(v, 0.5 * (pts[4] + pts[5]) - 0.5 * (pts[1] + pts[2])) < 0) v = -v;
  const int half = std::max(2, static_cast<int>(std::lround(0.15 * d)));
  std::array<std::vector<double>, 3> ch;
  for (int side = 0; side < 2; ++side) {
    glm::dvec2 c = (side == 0 ? pts[0] - 0.15 * d * u : pts[3] + 0.15 * d * u) + 0.9 * d * v;
    cv::Rect r(static_cast<int>(std::lround(c.x)) - half, static_cast<int>(std::lround(c.y)) - half, 2 * half + 1, 2 * half + 1);
    if ((r & cv::Rect(0, 0, bgr.cols, bgr.rows)) != r) return none;
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) {
        const auto& px = bgr.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) ch[k].push_back(px[k]);
      }
  }
  return {quantile(ch[0], 0.5), quantile(ch[1], 0.5), quantile(ch[2], 0.5)};
}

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
      worst = std::max(worst, estimatePosePosit(m.posePoints, img, CameraIntrinsics::withFieldOfView(640, 480, 26)).rmsErrorPx);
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
        for (size_t i = 0; i < pf.size(); ++i) avg[i] += glm::dvec2(img[i].x - c.x, -(img[i].y - c.y)) * k / static_cast<double>(marked.size());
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

void filterTrack(FaceTrack& track, const FaceModel& model, const CameraIntrinsics& camera, int halfWidth) {
  THEAD_ASSERT(halfWidth >= 0 && halfWidth <= 10, "halfWidth must be 0..10");
  if (halfWidth == 0 || track.frames.empty()) return;
  // Binomial weights: C(2h, h + k).
  std::vector<double> w(2 * halfWidth + 1, 1.0);
  for (int i = 1; i <= 2 * halfWidth; ++i) w[i] = w[i - 1] * (2 * halfWidth - i + 1) / i;
  const size_t n = track.frames.size();
  const size_t pts = track.pointNames.size();
  std::vector<std::vector<glm::dvec2>> smoothed(n);
  for (size_t f = 0; f < n; ++f) {
    smoothed[f] = track.frames[f].points;
    if (!track.frames[f].found) continue;
    for (size_t p = 0; p < pts; ++p) {
      glm::dvec2 acc(0.0);
      double sw = 0;
      // Symmetric window, shrunk to stay inside the run of found frames (no lag at the ends).
      int h = halfWidth;
      for (int k = 1; k <= h; ++k) {
        bool okL = f >= static_cast<size_t>(k) && track.frames[f - k].found && !std::isnan(track.frames[f - k].points[p].x);
        bool okR = f + k < n && track.frames[f + k].found && !std::isnan(track.frames[f + k].points[p].x);
        if (!okL || !okR) {
          h = k - 1;
          break;
        }
      }
      for (int k = -h; k <= h; ++k) {
        double wk = w[static_cast<size_t>(k + halfWidth)];
        acc += wk * track.frames[f + k].points[p];
        sw += wk;
      }
      if (sw > 0 && !std::isnan(acc.x)) smoothed[f][p] = acc / sw;
    }
  }
  std::vector<int> poseIdx;
  for (const auto& n2 : poseFeatures()) poseIdx.push_back(track.pointIndex(n2));
  for (size_t f = 0; f < n; ++f) {
    FaceFrame& fr = track.frames[f];
    if (!fr.found) continue;
    fr.points = smoothed[f];
    if (std::find(poseIdx.begin(), poseIdx.end(), -1) != poseIdx.end()) continue;
    std::vector<glm::dvec2> img;
    for (int i : poseIdx) img.push_back(fr.points[static_cast<size_t>(i)]);
    fr.pose = estimatePosePosit(model.posePoints, img, camera).pose;
  }
}

/// The lips and the opening between them down the mouth's midline (three columns around cx):
/// rows of lip colour (the lip mask, or the lips' hue), and between an upper and a lower lip the
/// opening -- rows darker than the lips (the cavity, or a closed mouth's line) or of the teeth's
/// paler, yellower hue. The scan spans the lip mask's extent and the corner axis +- 0.4 of the
/// mouth width, since the mask can miss a thin upper lip in shadow when the mouth opens. Sets
/// the outer and inner lip midpoints and the opening (0 for a closed mouth's one-row line).
template <typename Set>
void measureMidline(const cv::Mat& bgr, const cv::Mat& mouth, const cv::Rect& box, int cx, double axis, double width, Set&& set,
                    double& heightPx) {
  int y0 = box.y, y1 = box.y + box.height - 1;
  y0 = std::clamp(std::min(y0, static_cast<int>(std::floor(axis - 0.4 * width))), 0, bgr.rows - 1);
  y1 = std::clamp(std::max(y1, static_cast<int>(std::ceil(axis + 0.4 * width))), 0, bgr.rows - 1);
  const int n = y1 - y0 + 1;
  if (n < 3) return;
  std::vector<double> lum(n), sat(n), gr(n);
  std::vector<char> inMask(n);
  double lipLum = 0, lipGr = 0;
  int lipCount = 0;
  for (int k = 0; k < n; ++k) {
    const int y = y0 + k;
    double L = 0, S = 0, G = 0;
    int m = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = std::clamp(cx + dx, 0, bgr.cols - 1);
      const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      const double mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
      L += (mx + mn) / 2 / 3;
      S += (mx > 0 ? (mx - mn) / mx : 0) / 3;
      G += (p[2] > 0 ? static_cast<double>(p[1]) / p[2] : 1.0) / 3;
      if (mouth.at<uchar>(y, x)) {
        ++m;
        lipLum += (mx + mn) / 2, lipGr += p[2] > 0 ? static_cast<double>(p[1]) / p[2] : 1.0, ++lipCount;
      }
    }
    lum[k] = L, sat[k] = S, gr[k] = G, inMask[k] = m >= 2;
  }
  if (!lipCount) return;
  lipLum /= lipCount, lipGr /= lipCount;
  auto lipRow = [&](int k) { return inMask[k] || (std::abs(gr[k] - lipGr) < 0.06 && sat[k] > 0.35 && lum[k] >= 0.8 * lipLum); };
  // How open a row looks, 0..1, 0.5 at the classification's edge: darker than the lips (0.5 at
  // 0.8 of their luminance, 1 from 0.6), or teeth (bright and grey, or 0.2 paler in green/red
  // than the lips).
  std::vector<double> open(n);
  for (int k = 0; k < n; ++k) {
    const double dark = std::clamp(0.5 + (0.8 * lipLum - lum[k]) / (0.4 * lipLum), 0.0, 1.0);
    double teeth = 0;
    if (!lipRow(k)) {
      if (lum[k] > 1.25 * lipLum && sat[k] < 0.25) teeth = 1;
      else if (lum[k] >= 0.6 * lipLum) teeth = std::clamp(0.5 + (gr[k] - lipGr - 0.2) / 0.2, 0.0, 1.0);
    }
    open[k] = std::max(dark, teeth);
  }
  auto opening = [&](int k) { return open[k] >= 0.5; };
  auto lipWithin = [&](int from, int step) {
    for (int k = from, i = 0; i < 3 && k >= 0 && k < n; k += step, ++i)
      if (lipRow(k)) return k;
    return -1;
  };
  // Runs of opening rows with a lip above and below; the one nearest the corner axis.
  int bestA = -1, bestB = -1;
  double bestD = 1e9;
  for (int k = 0; k < n;) {
    if (!opening(k)) {
      ++k;
      continue;
    }
    int e = k;
    while (e + 1 < n && opening(e + 1)) ++e;
    if (lipWithin(k - 1, -1) >= 0 && lipWithin(e + 1, 1) >= 0) {
      const double d = std::abs(y0 + 0.5 * (k + e) - axis);
      if (d < bestD && d < 0.3 * width) bestD = d, bestA = k, bestB = e;
    }
    k = e + 1;
  }
  if (bestA < 0) {
    // No opening between lips: a closed mouth, its line the darkest row near the axis.
    const int c = std::clamp(static_cast<int>(std::lround(axis)) - y0, 0, n - 1), reach = std::max(1, static_cast<int>(0.15 * width));
    bestA = c;
    for (int k = std::max(0, c - reach); k <= std::min(n - 1, c + reach); ++k)
      if (lum[k] < lum[bestA]) bestA = k;
    bestB = bestA;
  }
  // The outer edges: the lip rows reaching up and down from the opening (one-row gaps allowed);
  // where no lip row borders it, the lip mask's extent.
  auto reach = [&](int from, int step, int fallback) {
    int k = lipWithin(from, step);
    if (k < 0) return fallback;
    while (k + step >= 0 && k + step < n && (lipRow(k + step) || (k + 2 * step >= 0 && k + 2 * step < n && lipRow(k + 2 * step))))
      k += lipRow(k + step) ? step : 2 * step;
    return k;
  };
  const int top = reach(bestA - 1, -1, std::clamp(box.y - y0, 0, n - 1));
  const int bottom = reach(bestB + 1, 1, std::clamp(box.y + box.height - 1 - y0, 0, n - 1));
  set("upper-lip-outer", {static_cast<double>(cx), y0 + top - 0.5});
  set("lower-lip-outer", {static_cast<double>(cx), y0 + bottom + 0.5});
  // The inner edges where the openness crosses 0.5 between the run's end rows and their
  // neighbours (sub-pixel); a closed mouth's line is about a row wide, so the opening is the
  // width less one row (an opening of h sharp rows measures h - 1, as between row centres).
  auto edge = [&](int in, int out) {
    if (out < 0 || out >= n || !(open[in] > open[out])) return 0.5;
    return std::clamp((open[in] - 0.5) / (open[in] - open[out]), 0.0, 1.0);
  };
  const double upper = y0 + bestA - edge(bestA, bestA - 1), lower = y0 + bestB + edge(bestB, bestB + 1);
  const double span = lower - upper;
  const double mid = 0.5 * (upper + lower);
  const double h = std::max(0.0, span - 1);
  set("upper-lip", {static_cast<double>(cx), mid - h / 2});
  set("lower-lip", {static_cast<double>(cx), mid + h / 2});
  heightPx = h;
}

/// The distance between the eye centres in the person's layout, in inner eye-corner distances.
double layoutEyeSpan(const FaceModel& model) {
  glm::dvec2 lc = 0.5 * (model.expected("eye-left-outer", {0, 0}, 1) + model.expected("eye-left-inner", {0, 0}, 1));
  glm::dvec2 rc = 0.5 * (model.expected("eye-right-outer", {0, 0}, 1) + model.expected("eye-right-inner", {0, 0}, 1));
  return glm::length(lc - rc);
}

/// The pair of regions that best fits an eye pair (Eq. 2-5): about level, their centres
/// modelSpan apart, of similar areas, plus bonus(a, b). left is the talent's left eye (the
/// viewer's right); both null when no pair is level enough.
struct EyePair {
  const Blob *left = nullptr, *right = nullptr;
  double score = -1e9;
};
template <typename Bonus>
EyePair bestEyePair(const std::vector<Blob>& bs, double modelSpan, Bonus&& bonus) {
  EyePair best;
  if (!(modelSpan > 0)) return best;
  for (const auto& a : bs)
    for (const auto& b : bs) {
      if (&a == &b || a.centroid.x >= b.centroid.x) continue;  // a is the viewer's left: the talent's right eye
      const double dx = b.centroid.x - a.centroid.x, dy = std::abs(b.centroid.y - a.centroid.y);
      if (dy > 0.3 * dx) continue;
      double score = 1 - std::abs(glm::length(b.centroid - a.centroid) - modelSpan) / modelSpan;
      score += 1 - std::abs(a.area - b.area) / static_cast<double>(std::max(a.area, b.area));
      score += bonus(a, b);
      if (score > best.score) best = {&b, &a, score};
    }
  return best;
}

/// The shape/texture filter's eye pair (§2.6.2, one more candidate source): the pair of its
/// components in the upper face that best fits the layout's eye distance (Eq. 2-5) and each
/// other's size; the four corners (talent's right outer, right inner, left inner, left outer)
/// at the components' ends. False when the model has no tuned filter or no pair fits.
bool shapeEyePair(const cv::Mat& bgr, const cv::Rect& faceBox, const FaceModel& model, double expectD, glm::dvec2 corners[4]) {
  if (!(model.shapeScan.bestScore > 0) || faceBox.area() == 0) return false;
  const cv::Rect upper(faceBox.x, faceBox.y, faceBox.width, faceBox.height * 3 / 5);
  cv::Mat bin = shapeFilter(bgr, model.shapeScan.best, upper);
  cv::Mat labels;
  std::vector<Blob> bs = blobs(bin, labels, 3);
  const EyePair p = bestEyePair(bs, layoutEyeSpan(model) * expectD, [](const Blob&, const Blob&) { return 0.0; });
  if (!p.left || p.score < 1.5) return false;
  const Blob *l = p.left, *r = p.right;
  auto [rl, rr] = extremes(labels, *r);
  auto [ll, lr] = extremes(labels, *l);
  corners[0] = rl, corners[1] = rr, corners[2] = ll, corners[3] = lr;
  return true;
}

/// Tracking through blinks: an eye corner whose best kernel match is below kRigidTrustNcc and
/// that moved since the last frame otherwise than the nostrils (the head) by more than
/// max(kRigidJump x the inner eye-corner distance, kRigidJumpPx) has slid onto a closing lid;
/// it is held, moved with the nostrils. Chosen on the virtual talent (blinks with known truth)
/// and GRID s1 (where it holds 9% of frames' eye corners) -- see the issue-6 note.
constexpr double kRigidJump = 0.05;
constexpr double kRigidJumpPx = 2.0;
constexpr double kRigidTrustNcc = 0.75;

FaceFrame analyzeFrame(const cv::Mat& bgr, const FaceModel& model, const CameraIntrinsics& camera, const FaceFrame* previous,
                       const cv::Mat* previousBgr) {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "frames are 8-bit BGR");
  FaceFrame out;
  const auto& names = analysisPointNames();
  out.points.assign(names.size(), glm::dvec2(std::nan(""), std::nan("")));
  auto set = [&](const std::string& n, glm::dvec2 p) {
    out.points[std::find(names.begin(), names.end(), n) - names.begin()] = p;
  };
  // Buffers kept between frames (per thread): fresh full-frame images each frame cost more in
  // page faults than the analysis itself.
  struct Workspace {
    cv::Mat skin, lip, face, labels, inFace, holes, roi, holeLabels, holeFull, grey, fl, lipLabels, mouth, ml, tmp;
  };
  thread_local Workspace ws;
  cv::cvtColor(bgr, ws.grey, cv::COLOR_BGR2GRAY);  // luminance, once a frame
  cv::Mat& grey = ws.grey;
  // 1. The face: the largest region of skin or lip colour.
  model.skin.mask(bgr, ws.skin);
  model.lips.mask(bgr, ws.lip);
  cv::Mat& skin = ws.skin;
  cv::Mat& lip = ws.lip;
  cv::bitwise_or(skin, lip, ws.face);
  cv::Mat& face = ws.face;
  cv::morphologyEx(face, face, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  cv::Mat& labels = ws.labels;
  auto faces = blobs(face, labels, 200);
  out.flags = 0;
  Blob faceBlob;
  const bool colourFace = !faces.empty();
  if (colourFace) {
    faceBlob = *std::max_element(faces.begin(), faces.end(), [](const Blob& a, const Blob& b) { return a.area < b.area; });
  } else {
    // No region of the person's colours (light far off the training's, a grey frame): the face's
    // box from the last frame's points when tracking, else from OpenCV's face cascade, else from
    // the motion since the last frame; the kernels (luminance) can still find the points.
    cv::Rect box;
    const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
    if (previous && previous->found && previous->points.size() == names.size()) {
      cv::Rect2d r;
      for (const auto& p : previous->points)
        if (!std::isnan(p.x)) r = r.empty() ? cv::Rect2d(p.x, p.y, 1, 1) : (r | cv::Rect2d(p.x, p.y, 1, 1));
      const double m = 0.6 * glm::length(previous->points[1] - previous->points[2]);
      box = cv::Rect(cv::Rect2d(r.x - m, r.y - m, r.width + 2 * m, r.height + 2 * m)) & frame;
    } else if (cascadeFace(model, grey, box)) {
      out.flags |= face_flags::kCascadeFace;
    } else if (previousBgr && motionBox(*previousBgr, grey, box)) {
      out.flags |= face_flags::kMotionFace;
    } else {
      out.flags = face_flags::kNoFace;
      return out;
    }
    faceBlob = Blob{box, 0, glm::dvec2(box.x + 0.5 * box.width, box.y + 0.5 * box.height), -1};  // no pixels
  }
  // 2. Holes of the face region: eyes, brows, nostrils, the mouth opening.
  cv::compare(labels, faceBlob.label, ws.inFace, cv::CMP_EQ);
  cv::bitwise_not(ws.inFace, ws.holes);
  cv::Mat& holeLabels = ws.holeLabels;
  ws.holes(faceBlob.box).copyTo(ws.roi);
  auto hs = blobs(ws.roi, holeLabels, 4);
  std::vector<Blob> inner;
  for (auto b : hs) {
    if (b.box.x == 0 || b.box.y == 0 || b.box.x + b.box.width >= faceBlob.box.width || b.box.y + b.box.height >= faceBlob.box.height) continue;
    b.box.x += faceBlob.box.x, b.box.y += faceBlob.box.y;
    b.centroid += glm::dvec2(faceBlob.box.x, faceBlob.box.y);
    inner.push_back(b);
  }
  ws.holeFull.create(bgr.size(), CV_32S);
  ws.holeFull.setTo(0);
  cv::Mat& holeFull = ws.holeFull;
  holeLabels.copyTo(holeFull(faceBlob.box));
  // 3. The eyes: the pair of holes that best fits the head model (Eq. 2-5), with the eye's
  // bright sclera.
  double expectD = previous && previous->found ? glm::length(previous->points[1] - previous->points[2]) : model.innerEyeDistancePx;
  if (!model.kernels.empty()) grey.convertTo(ws.fl, CV_32F);  // the kernels' luminance, once a frame
  const cv::Mat& fl = ws.fl;
  double skinLum = cv::mean(grey, skin)[0];
  std::map<const Blob*, double> brightest;  // each hole's brightest pixel, computed once
  for (const auto& h : inner) {
    double mx = 0;
    cv::minMaxLoc(grey(h.box), nullptr, &mx);
    brightest[&h] = mx;
  }
  // Eye centres are about 2.2 inner-corner distances apart: the model's layout says.
  const EyePair pair = bestEyePair(inner, layoutEyeSpan(model) * expectD, [&](const Blob& a, const Blob& b) {
    return brightest[&a] > skinLum && brightest[&b] > skinLum ? 1.0 : 0.0;  // sclera
  });
  const double bestScore = pair.score;
  const Blob *eyeL = pair.left, *eyeR = pair.right;
  // holeFull holds the holes' labels at their places in the frame.
  auto ext = [&](const Blob& b) { return extremes(holeFull, b); };
  bool eyesFound = eyeL && bestScore >= 1.5;
  const bool tracking = previous && previous->found && previous->points.size() == names.size();
  glm::dvec2 mid;
  double d = 0;
  if (!tracking && !model.kernels.empty()) {
    // Nothing to track: search the inner eye-corner kernels over the upper part of the face
    // (more reliable than the colour analysis's eye pair, which may take the brows at low
    // resolution); the colour pair stays when the kernels find nothing.
    const bool colourPair = eyesFound;
    eyesFound = false;
    cv::Rect upper(faceBlob.box.x, faceBlob.box.y, faceBlob.box.width, faceBlob.box.height * 3 / 5);
    glm::dvec2 found2[2];
    double ncc[2] = {-2, -2};
    const char* inner2[2] = {"eye-left-inner", "eye-right-inner"};
    for (int e = 0; e < 2; ++e)
      for (const auto& k : model.kernels) {
        if (k.point != inner2[e] || upper.width <= k.patch.cols || upper.height <= k.patch.rows) continue;
        cv::Mat res;
        cv::matchTemplate(fl(upper), k.patch, res, cv::TM_CCOEFF_NORMED);
        double mx;
        cv::Point at;
        cv::minMaxLoc(res, nullptr, &mx, nullptr, &at);
        if (mx > ncc[e]) ncc[e] = mx, found2[e] = glm::dvec2(upper.x + at.x, upper.y + at.y) + k.offset;
      }
    double dist = glm::length(found2[0] - found2[1]);
    if (ncc[0] > 0.5 && ncc[1] > 0.5 && std::abs(dist - model.innerEyeDistancePx) < 0.3 * model.innerEyeDistancePx) {
      mid = 0.5 * (found2[0] + found2[1]);
      d = dist;
      for (const char* n : {"eye-left-outer", "eye-right-outer"}) set(n, model.expected(n, mid, d));
      set("eye-left-inner", found2[0]);
      set("eye-right-inner", found2[1]);
      eyesFound = true;
      eyeL = eyeR = nullptr;
    }
    if (!eyesFound && colourPair) eyesFound = true;
  }
  if (!eyesFound && !tracking) {
    // Neither the colour analysis nor the kernels: the shape/texture filter's components.
    glm::dvec2 c[4];
    if (shapeEyePair(bgr, faceBlob.box, model, expectD, c)) {
      set("eye-right-outer", c[0]);
      set("eye-right-inner", c[1]);
      set("eye-left-inner", c[2]);
      set("eye-left-outer", c[3]);
      mid = 0.5 * (c[1] + c[2]);
      d = glm::length(c[2] - c[1]);
      eyesFound = true;
      eyeL = eyeR = nullptr;
      out.flags |= face_flags::kShapeEyes;
    }
  }
  if (!eyesFound && !tracking) {
    out.flags |= face_flags::kFeatureLost;
    return out;
  }
  if (eyesFound && eyeL) {
    auto [rl, rr] = ext(*eyeR);  // viewer's left eye = the talent's right: outer corner at the left
    auto [ll, lr] = ext(*eyeL);
    set("eye-right-outer", rl);
    set("eye-right-inner", rr);
    set("eye-left-inner", ll);
    set("eye-left-outer", lr);
    mid = 0.5 * (rr + ll);
    d = glm::length(ll - rr);
  } else if (!eyesFound) {
    // Lost in the colour analysis: start from the last frame's points.
    for (size_t i = 0; i < 4; ++i) out.points[i] = previous->points[i];
    mid = 0.5 * (previous->points[1] + previous->points[2]);
    d = glm::length(previous->points[1] - previous->points[2]);
  }
  if (eyesFound && tracking) {
    // The colour analysis may take brows or shadows for eyes: trust the tracked eyes when the
    // two disagree by more than a fifth of the eye distance.
    glm::dvec2 pm = 0.5 * (previous->points[1] + previous->points[2]);
    double pd = glm::length(previous->points[1] - previous->points[2]);
    if (glm::length(mid - pm) > 0.2 * pd || std::abs(d - pd) > 0.2 * pd) {
      for (size_t i = 0; i < 4; ++i) out.points[i] = previous->points[i];
      mid = pm;
      d = pd;
    }
  }
  if (!(d > 2)) return out;
  // 4. Nostrils: the holes nearest their places in the head model.
  for (const char* n : {"nostril-left", "nostril-right"}) {
    glm::dvec2 e = model.expected(n, mid, d);
    const Blob* best = nullptr;
    for (const auto& b : inner)
      if (&b != eyeL && &b != eyeR && glm::length(b.centroid - e) < 0.35 * d && (!best || glm::length(b.centroid - e) < glm::length(best->centroid - e)))
        best = &b;
    if (best) set(n, best->centroid);
  }
  // 5. Brows: holes above the eyes.
  for (int side : {1, -1}) {
    const char* inName = side > 0 ? "brow-left-inner" : "brow-right-inner";
    const char* outName = side > 0 ? "brow-left-outer" : "brow-right-outer";
    glm::dvec2 e = 0.5 * (model.expected(inName, mid, d) + model.expected(outName, mid, d));
    const Blob* best = nullptr;
    for (const auto& b : inner)
      if (&b != eyeL && &b != eyeR && glm::length(b.centroid - e) < 0.4 * d && (!best || b.area > best->area)) best = &b;
    if (!best) continue;
    auto [l, r] = ext(*best);
    // The left brow (the viewer's right) starts at its inner end; the right one at its outer.
    set(side > 0 ? inName : outName, l);
    set(side > 0 ? outName : inName, r);
  }
  // 6. The mouth: the lip region nearest its place; corners at its ends; the inner contour
  // from the non-lip run across the middle.
  {
    glm::dvec2 e = 0.5 * (model.expected("mouth-left", mid, d) + model.expected("mouth-right", mid, d));
    cv::Mat& lipLabels = ws.lipLabels;
    auto ls = blobs(lip, lipLabels, 10);
    const Blob* best = nullptr;
    for (const auto& b : ls)
      if (glm::length(b.centroid - e) < 0.8 * d && (!best || b.area > best->area)) best = &b;
    if (!best) out.flags |= face_flags::kMouthLost;
    if (best) {
      // Lips may part into an upper and a lower region: take every lip region near the best.
      ws.mouth.create(lip.size(), CV_8U);
      ws.mouth.setTo(0);
      cv::Mat& mouth = ws.mouth;
      cv::Rect box = best->box;
      for (const auto& b : ls)
        if (glm::length(b.centroid - best->centroid) < 0.5 * d) {
          cv::compare(lipLabels, b.label, ws.tmp, cv::CMP_EQ);
          mouth.setTo(255, ws.tmp);
          box |= b.box;
        }
      Blob all{box, 0, best->centroid, 255};
      mouth.convertTo(ws.ml, CV_32S);
      cv::Mat& ml = ws.ml;
      auto [l, r] = extremes(ml, all);
      set("mouth-right", l);  // viewer's left = the talent's right
      set("mouth-left", r);
      out.mouthWidthPx = glm::length(r - l);
      int cx = static_cast<int>(std::lround(0.5 * (l.x + r.x)));
      measureMidline(bgr, mouth, box, cx, 0.5 * (l.y + r.y), out.mouthWidthPx, set, out.mouthHeightPx);
    }
  }
  // 7. Correlation refinement (§2.6.2, high-accuracy feature points): each eye corner, nostril
  // and brow end with kernels is searched around its coarse position (the colour analysis, or
  // the last frame, or the layout) by normalized cross-correlation of luminance -- mean-removed
  // and normalized, so robust to lighting as the thesis's high-pass filter is -- with the peak
  // refined to sub-pixel by a parabola in x and in y.
  if (!model.kernels.empty()) {
    double worst = 1;
    std::vector<size_t> held;   // points held from the last frame
    std::vector<double> nccOf(names.size(), -2);  // each point's best match
    glm::dvec2 nostrilMove[2];  // displacement since the last frame of the nostrils matched well
    int movedCount = 0;
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string& n = names[i];
      if (n.find("lip") != std::string::npos) continue;  // the lip midpoints: colour only
      const bool corner = n.rfind("mouth", 0) == 0;       // mouth corners: kernels only where they match well
      if (corner && std::isnan(out.points[i].x)) continue;
      // Start points: the colour analysis (or the layout) and, when tracking, the last frame's
      // point; the better match wins, so tracking neither drifts nor loses a feature the colour
      // analysis misses.
      std::vector<glm::dvec2> starts;
      glm::dvec2 c = out.points[i];
      if (std::isnan(c.x)) c = model.expected(n, mid, d);
      starts.push_back(c);
      if (tracking && !std::isnan(previous->points[i].x) && glm::length(previous->points[i] - c) > 1.0) starts.push_back(previous->points[i]);
      // Between frames a feature moves little; without a last frame the colour result may be off more.
      const int radius = std::max(3, static_cast<int>(std::lround((tracking ? 0.15 : 0.35) * d)));
      // Mouth corners: of the kernels cut from the recording, only the one cut at the mouth
      // shape nearest this frame's (as the colour analysis measured it; thesis Fig. 2.23).
      const FaceModel::Kernel* shaped = nullptr;
      if (corner) {
        const glm::dvec2 shape(out.mouthWidthPx / d, out.mouthHeightPx / d);
        double bestDist = 1e18;
        for (const auto& k : model.kernels)
          if (k.point == n && k.recorded() && glm::length(k.shape - shape) < bestDist) bestDist = glm::length(k.shape - shape), shaped = &k;
      }
      double bestNcc = -2;
      glm::dvec2 bestPos = c;
      for (const glm::dvec2& start : starts)
        for (const auto& k : model.kernels) {
          if (k.point != n || (corner && k.recorded() && &k != shaped)) continue;
          KernelMatch km = matchKernel(fl, k, start, radius);
          if (km.ncc > bestNcc) bestNcc = km.ncc, bestPos = km.point;
        }
      nccOf[i] = bestNcc;
      if (corner) {
        if (bestNcc > 0.8) out.points[i] = bestPos;
        continue;
      }
      if (bestNcc > -2) {
        if (bestNcc < 0.25) {
          // Nothing like the feature here (a blink hides the eye corners): hold the last frame's
          // point when tracking, at a low confidence; otherwise the point is lost.
          out.points[i] = tracking ? previous->points[i] : glm::dvec2(std::nan(""), std::nan(""));
          worst = std::min(worst, 0.25);
          if (tracking) out.flags |= face_flags::kHeld, held.push_back(i);
        } else {
          if (tracking && bestNcc >= 0.6 && n.rfind("nostril", 0) == 0 && !std::isnan(previous->points[i].x) && movedCount < 2)
            nostrilMove[movedCount++] = bestPos - previous->points[i];
          out.points[i] = bestPos;
          if (std::find(poseFeatures().begin(), poseFeatures().end(), n) != poseFeatures().end()) worst = std::min(worst, bestNcc);
        }
      }
    }
    // The nostrils matched well say how the head moved since the last frame. An eye corner
    // matched weakly that moved otherwise (kRigidJump, kRigidJumpPx) slid onto a closing lid:
    // it is held too. Held points move with the head.
    if (movedCount == 2 && glm::length(nostrilMove[0] - nostrilMove[1]) < 0.05 * d) {
      const glm::dvec2 head = 0.5 * (nostrilMove[0] + nostrilMove[1]);
      for (size_t i = 0; i < 4; ++i) {  // the eye corners come first in names
        if (std::find(held.begin(), held.end(), i) != held.end() || std::isnan(previous->points[i].x) || nccOf[i] >= kRigidTrustNcc) continue;
        if (glm::length(out.points[i] - previous->points[i] - head) > std::max(kRigidJump * d, kRigidJumpPx)) {
          out.points[i] = previous->points[i];
          held.push_back(i);
          out.flags |= face_flags::kHeld;
          worst = std::min(worst, 0.25);
        }
      }
      for (size_t i : held) out.points[i] += head;
    }
    out.confidence = worst;
  }
  {
    glm::dvec2 l = out.points[std::find(names.begin(), names.end(), "mouth-right") - names.begin()];
    glm::dvec2 r = out.points[std::find(names.begin(), names.end(), "mouth-left") - names.begin()];
    if (!std::isnan(l.x) && !std::isnan(r.x)) out.mouthWidthPx = glm::length(r - l);
  }
  // 8. Pose from the eye corners and nostrils.
  std::vector<glm::dvec2> img;
  for (const auto& n : poseFeatures()) {
    glm::dvec2 p = out.points[std::find(names.begin(), names.end(), n) - names.begin()];
    if (std::isnan(p.x)) {
      out.flags |= face_flags::kFeatureLost;
      return out;
    }
    img.push_back(p);
  }
  out.skinBgr = skinReference(bgr, img);
  // Plausibility: the six points must look like this person's face -- a similarity transform
  // of the trained layout fits them within a fifth of the eye distance -- and like a head --
  // POSIT reprojects them within a fifth of it (the 3D points are the generic model's or fitted
  // to a frontal frame: their error counts too) and no angle passes 30 degrees. Otherwise
  // the frame is not found (the points stay in the CSV for inspection).
  {
    std::vector<std::complex<double>> z, w;
    for (size_t i = 0; i < img.size(); ++i) {
      glm::dvec2 l = model.expected(poseFeatures()[i], {0, 0}, 1);
      z.emplace_back(img[i].x, img[i].y);
      w.emplace_back(l.x, l.y);
    }
    std::complex<double> zc(0), wc(0);
    for (size_t i = 0; i < z.size(); ++i) zc += z[i] / 6.0, wc += w[i] / 6.0;
    std::complex<double> num(0);
    double den = 0;
    for (size_t i = 0; i < z.size(); ++i) num += std::conj(w[i] - wc) * (z[i] - zc), den += std::norm(w[i] - wc);
    std::complex<double> a = den > 0 ? num / den : std::complex<double>(0);
    double worstFit = 0;
    for (size_t i = 0; i < z.size(); ++i) worstFit = std::max(worstFit, std::abs(a * (w[i] - wc) + zc - z[i]));
    // A head pitched or turned foreshortens the layout: the nostrils come nearer the eyes (or
    // go further) than a similarity allows. Second chance: an affine fit whose two axes keep
    // their scale ratio within what +-30 degrees of pitch and yaw make of a face (0.6..1.6,
    // the nose standing out of the eye plane) and stay near perpendicular, fitting within a
    // tenth of the eye distance.
    if (std::abs(a) > 2 && worstFit > 0.2 * std::abs(a)) {
      // Least squares of z = p * wx + q * wy + t over the centred points (complex p, q).
      double sxx = 0, sxy = 0, syy = 0;
      std::complex<double> bx(0), by(0);
      for (size_t i = 0; i < z.size(); ++i) {
        const std::complex<double> d = w[i] - wc, e = z[i] - zc;
        sxx += d.real() * d.real(), sxy += d.real() * d.imag(), syy += d.imag() * d.imag();
        bx += d.real() * e, by += d.imag() * e;
      }
      const double det = sxx * syy - sxy * sxy;
      if (det > 1e-12) {
        const std::complex<double> pcol = (syy * bx - sxy * by) / det, qcol = (sxx * by - sxy * bx) / det;
        const double sx = std::abs(pcol), sy = std::abs(qcol);
        const double cosAngle = std::abs((std::conj(pcol) * qcol).real()) / std::max(1e-9, sx * sy);
        double affineFit = 0;
        for (size_t i = 0; i < z.size(); ++i) {
          const std::complex<double> d = w[i] - wc;
          affineFit = std::max(affineFit, std::abs(pcol * d.real() + qcol * d.imag() + zc - z[i]));
        }
        const double ratio = sy / std::max(1e-9, sx);
        if (ratio > 0.6 && ratio < 1.6 && cosAngle < 0.35 && affineFit <= 0.15 * sx) worstFit = 0.2 * std::abs(a) * (0.5 + affineFit / (0.3 * sx));
      }
    }
    if (!(std::abs(a) > 2) || worstFit > 0.2 * std::abs(a)) {  // |a| is the eye distance
      out.flags |= face_flags::kNotThisFace;
      return out;
    }
    out.confidence = std::min(out.confidence, 1.0 - std::min(1.0, worstFit / (0.2 * std::abs(a))) * 0.5);
  }
  PoseEstimate pe = estimatePosePosit(model.posePoints, img, camera);
  out.pose = pe.pose;
  {
    double span = glm::length(img[1] - img[2]);
    glm::dvec3 r = glm::abs(pe.pose.rotationDeg);
    if (pe.rmsErrorPx > 0.2 * span || std::max({r.x, r.y, r.z}) > 30) {
      out.flags |= face_flags::kPoseImplausible;
      return out;
    }
  }
  // Without the person's colours only the kernels vouch for the points: they must match well
  // (a grey, undecodable frame's noise otherwise passes the gates and is then tracked from).
  if (!colourFace && (model.kernels.empty() || out.confidence < kNoColourMinNcc)) {
    out.flags |= face_flags::kFeatureLost;
    return out;
  }
  out.found = true;
  out.confidence = std::min(model.kernels.empty() ? 1.0 : out.confidence, std::clamp(1.0 - pe.rmsErrorPx / 3.0, 0.0, 1.0));
  const double mmPerPx = pe.pose.translationMm.z / camera.fx;
  out.mouthWidthMm = out.mouthWidthPx * mmPerPx;
  out.mouthHeightMm = out.mouthHeightPx * mmPerPx;
  // The eyes' opening: the run of non-skin pixels (sclera, iris, lashes) across the middle of
  // each eye, perpendicular to its corners' axis; a closed lid is skin. Mean of both eyes.
  {
    const double reach = 0.35 * glm::length(img[1] - img[2]);
    double gap = 0;
    for (int e = 0; e < 2; ++e) {
      const glm::dvec2 a = img[2 * e], b = img[2 * e + 1], m = 0.5 * (a + b);
      glm::dvec2 u = b - a;
      u = glm::dvec2(-u.y, u.x) / std::max(1e-9, glm::length(u));
      auto isSkin = [&](glm::dvec2 q) {
        const int x = static_cast<int>(std::lround(q.x)), y = static_cast<int>(std::lround(q.y));
        return x < 0 || y < 0 || x >= skin.cols || y >= skin.rows || skin.at<uint8_t>(y, x) != 0;
      };
      if (isSkin(m)) continue;
      for (double side : {-1.0, 1.0}) {
        double t = 0.5;
        while (t < reach && !isSkin(m + side * t * u)) t += 0.5;
        gap += t - 0.25;
      }
    }
    out.eyeHeightMm = 0.5 * gap * mmPerPx;
  }
  return out;
}

}  // namespace thead::core
