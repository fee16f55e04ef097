#include "thead/pipeline/BlindStrips.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/base/Random.h"
#include "thead/media/VideoReader.h"

namespace thead::core {

bool BlindStripOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (frames < 1 || frames > 100) return fail("a strip holds 1 to 100 frames");
  if (!(stepSeconds > 0)) return fail("the frames of a strip need a positive step");
  if (!(scale >= 1 && scale <= 8)) return fail("the strips' scale must lie in 1..8");
  return true;
}

namespace {

/// The mouth's centre and width (pixels) over the frames the track found: the median of each, so
/// that a frame or two whose mouth was found somewhere else (a 3D video's lgwg2n, 2026-12-24: its
/// box fell on the backdrop) do not move the box.
bool medianMouth(const FaceTrack& t, cv::Point2d& centre, double& width) {
  const int l = t.pointIndex("mouth-left"), r = t.pointIndex("mouth-right");
  if (l < 0 || r < 0) return false;
  std::vector<double> xs, ys, ws;
  for (const FaceFrame& f : t.frames) {
    if (!f.found || f.points.size() <= static_cast<size_t>(std::max(l, r))) continue;
    const glm::dvec2 a = f.points[l], b = f.points[r];
    if (!std::isfinite(a.x + a.y + b.x + b.y)) continue;
    xs.push_back((a.x + b.x) / 2), ys.push_back((a.y + b.y) / 2), ws.push_back(glm::length(b - a));
  }
  if (xs.empty()) return false;
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  centre = {median(xs), median(ys)}, width = median(ws);
  return true;
}

constexpr double kFirstStripSeconds = 0.4;  ///< the default strips' start, past the silence before the first word

/// A video's length, seconds (its last frame's start).
double videoSeconds(const std::filesystem::path& video) {
  auto r = VideoReader::open(video);
  return static_cast<double>(r->frameCount() - 1) / r->info().rate.perSecond();
}

/// One strip: the box around `centre` of each chosen frame, side by side, enlarged.
cv::Mat strip(const std::filesystem::path& video, cv::Point2d centre, cv::Size box, double startSeconds,
              const BlindStripOptions& o) {
  auto r = VideoReader::open(video);
  const double fps = r->info().rate.perSecond();
  const cv::Size cell(static_cast<int>(std::lround(box.width * o.scale)),
                      static_cast<int>(std::lround(box.height * o.scale)));
  cv::Mat out(cell.height, cell.width * o.frames + 4 * (o.frames - 1), CV_8UC3, cv::Scalar(40, 40, 40));
  // The box, kept inside the frame where it fits (the chin of a low-set head near the bottom edge).
  const int w = r->info().width, h = r->info().height;
  const cv::Rect want(
      std::clamp(static_cast<int>(std::lround(centre.x - box.width / 2.0)), 0, std::max(0, w - box.width)),
      std::clamp(static_cast<int>(std::lround(centre.y - box.height * 0.3)), 0, std::max(0, h - box.height)), box.width,
      box.height);
  const cv::Rect have = want & cv::Rect(0, 0, w, h);
  for (int k = 0; k < o.frames; ++k) {
    const int64_t n = std::min<int64_t>(r->frameCount() - 1, std::lround((startSeconds + k * o.stepSeconds) * fps));
    const cv::Mat frame = r->frame(n);
    cv::Mat crop(box, CV_8UC3, cv::Scalar(0, 0, 0));
    if (have.area() > 0) frame(have).copyTo(crop(cv::Rect(have.tl() - want.tl(), have.size())));
    cv::Mat big;
    cv::resize(crop, big, cell, 0, 0, cv::INTER_CUBIC);
    big.copyTo(out(cv::Rect(k * (cell.width + 4), 0, cell.width, cell.height)));
  }
  return out;
}

}  // namespace

BlindStripKey writeBlindStrips(const std::filesystem::path& synthesized, const FaceTrack& synthesizedTrack,
                               const std::filesystem::path& recorded, const FaceTrack& recordedTrack,
                               const std::string& sentence, const std::filesystem::path& picture, uint64_t seed,
                               const BlindStripOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  cv::Point2d cs, cr;
  double ws = 0, wr = 0;
  const bool hs = medianMouth(synthesizedTrack, cs, ws), hr = medianMouth(recordedTrack, cr, wr);
  if (!hs && !hr) throw DataError("no mouth found in either video", ErrorContext::inFile(recorded));
  if (!hs) cs = cr, ws = wr;
  if (!hr) cr = cs, wr = ws;
  // The lower face: 2.4 mouth widths across, from a mouth width above the mouth to two below it.
  const double w = hr ? wr : ws;
  const cv::Size box(static_cast<int>(std::lround(2.4 * w)), static_cast<int>(std::lround(3.0 * w)));
  SplitMix64 rng(seed ^ (o.orderSeed * 0x9E3779B97F4A7C15ULL));
  BlindStripKey key{sentence, rng.uniform() < 0.5};
  // The strips start 0.4 s in (past the silence before the first word), or for another set of
  // strips (orderSeed) anywhere after that which leaves room for the whole strip in both videos.
  double start = kFirstStripSeconds;
  if (o.orderSeed != 0) {
    const double span = (o.frames - 1) * o.stepSeconds;
    const double room = std::min(videoSeconds(synthesized), videoSeconds(recorded)) - kFirstStripSeconds - span;
    start += std::max(0.0, room) * rng.uniform();
  }
  const cv::Mat a = strip(synthesized, cs, box, start, o), b = strip(recorded, cr, box, start, o);
  const cv::Mat& top = key.synthesisOnTop ? a : b;
  const cv::Mat& bottom = key.synthesisOnTop ? b : a;
  const int margin = 40;
  cv::Mat page(top.rows * 2 + 12, top.cols + margin, CV_8UC3, cv::Scalar(255, 255, 255));
  top.copyTo(page(cv::Rect(margin, 0, top.cols, top.rows)));
  bottom.copyTo(page(cv::Rect(margin, top.rows + 12, bottom.cols, bottom.rows)));
  for (int s = 0; s < 2; ++s)
    cv::putText(page, s == 0 ? "A" : "B", {8, s * (top.rows + 12) + top.rows / 2 + 10}, cv::FONT_HERSHEY_SIMPLEX, 1.0,
                cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  std::filesystem::create_directories(picture.parent_path().empty() ? "." : picture.parent_path());
  if (!cv::imwrite(picture.string(), page)) throw IoError("cannot write the strips", ErrorContext::inFile(picture));
  return key;
}

}  // namespace thead::core
