// The face sources besides the colours (OpenCV's cascade, motion) and the kernels' match.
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
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {

void checkFaceCascade(const FaceModel& model) {
  if (model.faceCascade.empty()) return;
  static std::mutex mutex;
  static std::set<std::string> good;
  std::lock_guard<std::mutex> lock(mutex);
  if (good.count(model.faceCascade)) return;
  cv::CascadeClassifier cascade;
  if (!std::filesystem::exists(model.faceCascade) || !cascade.load(model.faceCascade))
    throw DataError(
        "the face cascade can't be loaded (install opencv-data, or give the face model an empty "
        "faceCascade to analyse without it)",
        ErrorContext::inFile(model.faceCascade));
  good.insert(model.faceCascade);
}

namespace detail {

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
  box = *std::max_element(found.begin(), found.end(),
                          [](const cv::Rect& a, const cv::Rect& b) { return a.area() < b.area(); });
  return true;
}

/// Motion by frame differencing (thesis §2.6.2, "Motion Analysis"): the luminance difference
/// of two consecutive frames thresholded at kMotionThreshold, closed, its connected components
/// of at least kMotionMinArea pixels mark where large displacements occur; their bounding box,
/// widened by a fifth, is the moving head's. False when nothing moved that much or the box is
/// less than a sixth of the frame's height.
constexpr int kMotionThreshold = 20;  // grey levels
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
    cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
               stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    all = all.area() ? (all | r) : r;
  }
  if (all.height < grey.rows / 6) return false;
  const int mx = all.width / 10, my = all.height / 10;
  box =
      cv::Rect(all.x - mx, all.y - my, all.width + 2 * mx, all.height + 2 * my) & cv::Rect(0, 0, grey.cols, grey.rows);
  return true;
}

}  // namespace detail

KernelMatch matchKernel(const cv::Mat& fl, const FaceModel::Kernel& k, glm::dvec2 start, int radius) {
  KernelMatch m;
  cv::Point tl(static_cast<int>(std::lround(start.x - k.offset.x)) - radius,
               static_cast<int>(std::lround(start.y - k.offset.y)) - radius);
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

}  // namespace thead::core
