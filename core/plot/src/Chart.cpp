#include "thead/plot/Chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"

namespace thead::core {
namespace {

cv::Scalar bgr(Rgb c) { return cv::Scalar(c.b, c.g, c.r); }

/// A tick's text with as many decimals as the tick step needs (0.67, 0.68, not 0.7, 0.7).
std::string tickText(double v, double step = 0) {
  char buf[32];
  if (std::abs(v) >= 1e7 || (std::abs(v) < 1e-3 && v != 0))
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else if (std::abs(v - std::round(v)) < 1e-9)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else if (step > 0)
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6), v);
  else
    std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

double niceStep(double range, int targetTicks) {
  double raw = range / std::max(1, targetTicks);
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double f = raw / mag;
  double nice = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  return nice * mag;
}

enum class Align { Left, Center, Right };

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar color, int thickness = 1,
          Align align = Align::Left) {
  int base = 0;
  cv::Size size = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
  if (align == Align::Center) at.x -= size.width / 2;
  if (align == Align::Right) at.x -= size.width;
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv::LINE_AA);
}

}  // namespace

bool ChartOptions::isValid(std::string* why) const {
  auto bad = [&](const char* w) {
    if (why) *why = w;
    return false;
  };
  if (width < 200 || height < 150) return bad("chart must be at least 200 x 150 pixels");
  if (logX && xMin && *xMin <= 0) return bad("a logarithmic x axis needs xMin > 0");
  if (logY && yMin && *yMin <= 0) return bad("a logarithmic y axis needs yMin > 0");
  if (xMin && xMax && *xMin >= *xMax) return bad("xMin must be below xMax");
  if (yMin && yMax && *yMin >= *yMax) return bad("yMin must be below yMax");
  return true;
}

Rgb paletteColor(size_t i) {
  static const Rgb colors[] = {{31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
                               {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return colors[i % (sizeof colors / sizeof colors[0])];
}

cv::Mat renderChart(const ChartOptions& o, const std::vector<ChartSeries>& series) {
  std::string why;
  THEAD_ASSERT(o.isValid(&why), why.c_str());
  cv::Mat img(o.height, o.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 90, right = 45, top = o.title.empty() ? 25 : 50, bottom = 65;
  cv::Rect area(left, top, o.width - left - right, o.height - top - bottom);

  auto tx = [&](double x) { return o.logX ? std::log10(x) : x; };
  auto ty = [&](double y) { return o.logY ? std::log10(y) : y; };
  auto shown = [&](double x, double y) { return (!o.logX || x > 0) && (!o.logY || y > 0); };
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series) {
    THEAD_ASSERT(s.x.size() == s.y.size(), "series x and y differ in length");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!shown(s.x[i], s.y[i])) continue;
      x0 = std::min(x0, tx(s.x[i]));
      x1 = std::max(x1, tx(s.x[i]));
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  }
  if (x0 > x1) {
    x0 = 0;
    x1 = 1;
    y0 = 0;
    y1 = 1;
  }
  if (o.xMin) x0 = tx(*o.xMin);
  if (o.xMax) x1 = tx(*o.xMax);
  if (o.yMin) y0 = ty(*o.yMin);
  if (o.yMax) y1 = ty(*o.yMax);
  if (x1 - x0 < 1e-12) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  if (y1 - y0 < 1e-12) {
    y0 -= 0.5;
    y1 += 0.5;
  }
  if (!o.xMin && !o.xMax && !o.logX) {
    double pad = (x1 - x0) * 0.05;
    x0 -= pad;
    x1 += pad;
  }
  if (o.logX && !o.xMin && !o.xMax) {
    x0 = std::floor(x0);
    x1 = std::ceil(x1 + 1e-9);
  }
  if (o.logY && !o.yMin && !o.yMax) {
    y0 = std::floor(y0);
    y1 = std::ceil(y1 + 1e-9);
  }
  if (!o.yMin && !o.yMax && !o.logY) {
    double pad = (y1 - y0) * 0.05;
    y0 -= pad;
    y1 += pad;
  }

  auto px = [&](double x) { return area.x + static_cast<int>(std::lround((tx(x) - x0) / (x1 - x0) * area.width)); };
  auto py = [&](double y) {
    return area.y + area.height - static_cast<int>(std::lround((ty(y) - y0) / (y1 - y0) * area.height));
  };

  const cv::Scalar axis(0, 0, 0), grid(225, 225, 225);
  // y ticks
  if (o.logY) {
    for (double d = std::ceil(y0 - 1e-9); d <= y1 + 1e-9; d += 1) {
      int y = area.y + area.height - static_cast<int>(std::lround((d - y0) / (y1 - y0) * area.height));
      cv::line(img, {area.x, y}, {area.x + area.width, y}, grid, 1);
      cv::line(img, {area.x - 5, y}, {area.x, y}, axis, 1);
      const double v = std::pow(10.0, d);  // (10k, 100k, 1M: the margin holds four or five characters)
      const std::string label = v >= 1e6 ? tickText(v / 1e6) + "M" : v >= 1e4 ? tickText(v / 1e3) + "k" : tickText(v);
      text(img, label, {area.x - 8, y + 5}, 0.45, axis, 1, Align::Right);
    }
  } else {
    double ys = niceStep(y1 - y0, 8);
    for (double v = std::ceil(y0 / ys) * ys; v <= y1 + 1e-9; v += ys) {
      int y = py(v);
      cv::line(img, {area.x, y}, {area.x + area.width, y}, grid, 1);
      cv::line(img, {area.x - 5, y}, {area.x, y}, axis, 1);
      text(img, tickText(std::abs(v) < ys * 1e-6 ? 0.0 : v, ys), {area.x - 8, y + 5}, 0.45, axis, 1, Align::Right);
    }
  }
  // x ticks
  if (o.logX) {
    for (double d = std::ceil(x0); d <= x1 + 1e-9; d += 1) {
      int x = area.x + static_cast<int>(std::lround((d - x0) / (x1 - x0) * area.width));
      cv::line(img, {x, area.y}, {x, area.y + area.height}, grid, 1);
      cv::line(img, {x, area.y + area.height}, {x, area.y + area.height + 5}, axis, 1);
      text(img, tickText(std::pow(10.0, d)), {x, area.y + area.height + 22}, 0.45, axis, 1, Align::Center);
    }
  } else {
    double xs = niceStep(x1 - x0, 10);
    for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9; v += xs) {
      int x = area.x + static_cast<int>(std::lround((v - x0) / (x1 - x0) * area.width));
      cv::line(img, {x, area.y}, {x, area.y + area.height}, grid, 1);
      cv::line(img, {x, area.y + area.height}, {x, area.y + area.height + 5}, axis, 1);
      text(img, tickText(v, xs), {x, area.y + area.height + 22}, 0.45, axis, 1, Align::Center);
    }
  }
  cv::rectangle(img, area, axis, 1);
  if (!o.title.empty()) text(img, o.title, {o.width / 2, 32}, 0.65, axis, 1, Align::Center);
  if (!o.xLabel.empty()) text(img, o.xLabel, {area.x + area.width / 2, o.height - 15}, 0.55, axis, 1, Align::Center);
  if (!o.yLabel.empty()) {
    cv::Mat label(30, area.height, CV_8UC3, cv::Scalar(255, 255, 255));
    text(label, o.yLabel, {area.height / 2, 21}, 0.55, axis, 1, Align::Center);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    rotated.copyTo(img(cv::Rect(5, area.y, 30, area.height)));
  }

  int legendY = area.y + 20;
  for (const auto& s : series) {
    cv::Scalar c = bgr(s.color);
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size(); ++i)
      if (shown(s.x[i], s.y[i])) pts.push_back({px(s.x[i]), py(s.y[i])});
    if (s.lines && pts.size() > 1) cv::polylines(img, pts, false, c, 2, cv::LINE_AA);
    for (size_t i = 0; i < pts.size(); ++i) {
      if (s.markers) cv::circle(img, pts[i], 5, c, cv::FILLED, cv::LINE_AA);
      if (i < s.pointLabels.size() && !s.pointLabels[i].empty())
        text(img, s.pointLabels[i], pts[i] + cv::Point(8, -8), 0.5, c);
    }
    if (!s.name.empty()) {
      int lx = area.x + area.width - 170;
      cv::line(img, {lx, legendY - 5}, {lx + 25, legendY - 5}, c, 2, cv::LINE_AA);
      if (s.markers) cv::circle(img, {lx + 12, legendY - 5}, 4, c, cv::FILLED, cv::LINE_AA);
      text(img, s.name, {lx + 32, legendY}, 0.45, axis);
      legendY += 20;
    }
  }
  return img;
}

void writePng(const std::filesystem::path& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception& e) {
    throw IoError(std::string("cannot write PNG: ") + e.what(), ErrorContext::inFile(path));
  }
  if (!ok) throw IoError("cannot write PNG (does the folder exist?)", ErrorContext::inFile(path));
}

}  // namespace thead::core
