#include "thead/analysis/ShapeFilter.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/plot/Chart.h"

namespace thead::core {
namespace {

constexpr int kThresholdBins = 256;  // thresholds tried by Eq. 2-3, spread over the response's range

int odd(double v, int lo) { return std::max(lo, static_cast<int>(std::lround(v)) | 1); }

cv::Rect clampRect(const cv::Rect& r, const cv::Size& s) {
  if (r.area() == 0) return {0, 0, s.width, s.height};
  return r & cv::Rect(0, 0, s.width, s.height);
}

}  // namespace

bool ShapeFilterParams::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (averageW < 3 || averageH < 3 || averageW > 401 || averageH > 401)
    return fail("the averaging window must be 3..401 pixels");
  if (kernelW < 1 || kernelH < 1 || kernelW > 201 || kernelH > 201)
    return fail("the structuring kernel must be 1..201 pixels");
  if (!(std::abs(offset) <= 5)) return fail("the threshold offset must be within +-5 standard deviations");
  return true;
}

ShapeFilterParams ShapeFilterParams::forEyeDistance(double d) {
  ShapeFilterParams p;
  // An eye is about 0.8 d wide and 0.3 d high, the mouth 1.6 d by 0.5 d: the running average
  // spans more than an element, the kernel less than one.
  p.averageW = odd(1.2 * d, 5);
  p.averageH = odd(0.6 * d, 3);
  p.kernelW = odd(0.3 * d, 1);
  p.kernelH = odd(0.1 * d, 1);
  p.offset = 0.5;
  return p;
}

cv::Mat shapeResponse(const cv::Mat& image, const ShapeFilterParams& p) {
  std::string why;
  THEAD_ASSERT(p.isValid(&why), why.c_str());
  cv::Mat grey, f, avg, hp, out;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  grey.convertTo(f, CV_32F);
  // High-pass: the running average subtracted, the sign turned so dark elements are positive.
  cv::blur(f, avg, {p.averageW, p.averageH}, {-1, -1}, cv::BORDER_REPLICATE);
  hp = avg - f;
  // The structuring kernel: a rectangle of the elements' shape.
  cv::blur(hp, out, {p.kernelW, p.kernelH}, {-1, -1}, cv::BORDER_REPLICATE);
  return out;
}

double maxRunsThreshold(const cv::Mat& response, const cv::Rect& region) {
  THEAD_ASSERT(response.type() == CV_32F, "the response is 32-bit float");
  const cv::Rect r = clampRect(region, response.size());
  if (r.area() == 0) return 0;
  double lo, hi;
  cv::minMaxLoc(response(r), &lo, &hi);
  if (!(hi > lo)) return lo;
  // A run of above-threshold pixels starts at x where v[x] > t >= v[x-1] (or at the row's start
  // where v > t): every such pair adds one run to each threshold bin in [v[x-1], v[x]). One
  // pass fills a difference array over the bins; its prefix sums count the runs of each t.
  std::vector<int64_t> diff(kThresholdBins + 1, 0);
  const double scale = kThresholdBins / (hi - lo);
  auto bin = [&](double v) { return std::clamp(static_cast<int>((v - lo) * scale), 0, kThresholdBins); };
  for (int y = r.y; y < r.y + r.height; ++y) {
    const float* row = response.ptr<float>(y) + r.x;
    int prevBin = 0;  // before the row: below every threshold
    for (int x = 0; x < r.width; ++x) {
      const int b = bin(row[x]);
      if (b > prevBin) ++diff[static_cast<size_t>(prevBin)], --diff[static_cast<size_t>(b)];
      prevBin = b;
    }
  }
  int64_t runs = 0, best = -1;
  int bestBin = 0;
  for (int b = 0; b < kThresholdBins; ++b) {
    runs += diff[static_cast<size_t>(b)];
    if (runs > best) best = runs, bestBin = b;
  }
  return lo + (bestBin + 1 - 1e-6) / scale;  // pixels of bins above bestBin are above it
}

cv::Mat shapeFilter(const cv::Mat& image, const ShapeFilterParams& p, const cv::Rect& region) {
  cv::Mat resp = shapeResponse(image, p);
  const cv::Rect r = clampRect(region, resp.size());
  cv::Mat out = cv::Mat::zeros(resp.size(), CV_8U);
  if (r.area() == 0) return out;
  cv::Scalar mean, sd;
  cv::meanStdDev(resp(r), mean, sd);
  const double t = maxRunsThreshold(resp, r) + p.offset * sd[0];
  cv::Mat roi = out(r);
  cv::compare(resp(r), t, roi, cv::CMP_GT);
  return out;
}

std::vector<MarkedElement> markedElements(const std::vector<std::pair<std::string, glm::dvec2>>& points) {
  std::map<std::string, glm::dvec2> p(points.begin(), points.end());
  std::vector<MarkedElement> out;
  auto has = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (!p.count(n)) return false;
    return true;
  };
  if (!has({"eye-left-inner", "eye-right-inner"})) return out;
  const double d = glm::length(p["eye-left-inner"] - p["eye-right-inner"]);
  auto add = [&](const char* name, glm::dvec2 a, glm::dvec2 b) {
    glm::dvec2 c = 0.5 * (a + b);
    out.push_back({name, {c.x, c.y}, std::max(2.0, glm::length(a - b))});
  };
  if (has({"eye-left-outer"})) add("eye-left", p["eye-left-outer"], p["eye-left-inner"]);
  if (has({"eye-right-outer"})) add("eye-right", p["eye-right-outer"], p["eye-right-inner"]);
  for (const char* n : {"nostril-left", "nostril-right"})
    if (p.count(n)) out.push_back({n, {p[n].x, p[n].y}, std::max(2.0, 0.2 * d)});
  if (has({"mouth-left", "mouth-right"})) add("mouth", p["mouth-left"], p["mouth-right"]);
  return out;
}

double shapeFilterScore(const cv::Mat& binary, const std::vector<MarkedElement>& elements) {
  if (elements.empty()) return 0;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  int found = 0;
  for (const auto& e : elements) {
    const double reach = std::max(2.0, e.width / 3);
    for (int k = 1; k < n; ++k) {
      const cv::Point2d c(centroids.at<double>(k, 0), centroids.at<double>(k, 1));
      const double w = stats.at<int>(k, cv::CC_STAT_WIDTH);
      if (std::hypot(c.x - e.centre.x, c.y - e.centre.y) <= reach && w >= 0.5 * e.width && w <= 1.6 * e.width) {
        ++found;
        break;
      }
    }
  }
  return 100.0 * found / static_cast<double>(elements.size());
}

ShapeScan tuneShapeFilter(const std::vector<cv::Mat>& frames,
                          const std::vector<std::vector<std::pair<std::string, glm::dvec2>>>& points,
                          double eyeDistancePx) {
  THEAD_ASSERT(frames.size() == points.size(), "one point list per frame");
  std::vector<std::pair<const cv::Mat*, std::vector<MarkedElement>>> marked;
  for (size_t i = 0; i < frames.size(); ++i) {
    auto el = markedElements(points[i]);
    if (frames[i].empty() || el.size() < 5) continue;
    marked.push_back({&frames[i], el});
  }
  if (marked.empty())
    throw DataError("no marked frame has its eyes, nostrils and mouth corners to tune the shape filter on");
  // The region scored: the box of the elements, a mouth width around (the face, roughly).
  auto score = [&](const ShapeFilterParams& p) {
    double s = 0;
    for (const auto& [img, el] : marked) {
      cv::Rect box;
      for (const auto& e : el) box |= cv::Rect(static_cast<int>(e.centre.x), static_cast<int>(e.centre.y), 1, 1);
      const int m = static_cast<int>(eyeDistancePx);
      box = cv::Rect(box.x - m, box.y - m, box.width + 2 * m, box.height + 2 * m);
      s += shapeFilterScore(shapeFilter(*img, p, box), el);
    }
    return s / static_cast<double>(marked.size());
  };
  const double d = eyeDistancePx;
  // Coordinate scans from two starts (the default shape, and a kernel small enough to part the
  // nostrils), the better kept.
  auto scanFrom = [&](ShapeFilterParams start) {
    ShapeScan scan;
    scan.best = start;
    scan.bestScore = score(scan.best);
    for (int round = 0; round < 2; ++round) {
      for (int param = 0; param < 5; ++param) {
        std::vector<double> values;
        if (param == 4) {
          for (double v = -1.0; v <= 2.51; v += 0.25) values.push_back(v);
        } else {
          const double lo = param < 2 ? 0.3 * d : 0.04 * d, hi = param < 2 ? 2.5 * d : 1.0 * d;
          for (int k = 0; k < 12; ++k) values.push_back(odd(lo * std::pow(hi / lo, k / 11.0), param < 2 ? 3 : 1));
          values.erase(std::unique(values.begin(), values.end()), values.end());
        }
        std::vector<std::pair<double, double>> curve;
        ShapeFilterParams bestHere = scan.best;
        double bestHereScore = scan.bestScore;
        for (double v : values) {
          ShapeFilterParams p = scan.best;
          int* field[] = {&p.averageW, &p.averageH, &p.kernelW, &p.kernelH};
          if (param == 4)
            p.offset = v;
          else
            *field[param] = static_cast<int>(v);
          if (!p.isValid()) continue;
          const double s = score(p);
          curve.push_back({v, s});
          if (s > bestHereScore + 1e-9) bestHereScore = s, bestHere = p;
        }
        scan.best = bestHere;
        scan.bestScore = bestHereScore;
        if (param == 2) scan.kernelWScan = curve;
        if (param == 4) scan.offsetScan = curve;
      }
    }
    return scan;
  };
  ShapeFilterParams small = ShapeFilterParams::forEyeDistance(d);
  small.kernelW = odd(0.12 * d, 1), small.kernelH = odd(0.05 * d, 1);
  ShapeScan a = scanFrom(ShapeFilterParams::forEyeDistance(d)), b = scanFrom(small);
  ShapeScan scan = b.bestScore > a.bestScore ? b : a;
  return scan;
}

void writeShapeScanPlots(const ShapeScan& scan, const std::string& kernelPng, const std::string& offsetPng) {
  auto plot = [](const std::vector<std::pair<double, double>>& curve, const std::string& title,
                 const std::string& xLabel, const std::string& path) {
    ChartSeries s;
    s.name = "quality";
    for (const auto& [x, y] : curve) s.x.push_back(x), s.y.push_back(y);
    ChartOptions o;
    o.title = title;
    o.xLabel = xLabel;
    o.yLabel = "elements found (%)";
    o.yMin = 0;
    o.yMax = 100;
    writePng(path, renderChart(o, {s}));
  };
  plot(scan.kernelWScan, "Shape filter: structuring kernel width (Fig. 2.18)", "kernel width kx (pixels)", kernelPng);
  plot(scan.offsetScan, "Shape filter: threshold offset (Fig. 2.19)",
       "offset from the Eq. 2-3 threshold (standard deviations)", offsetPng);
}

}  // namespace thead::core
