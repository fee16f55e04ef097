#include "thead/player/MaskPreview.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/player/PartOverlay.h"

namespace thead::core {

MaskPreview previewMask(const TalkingHead& head, const std::string& part, const cv::Mat& alpha8, int64_t sampleFrame,
                        int64_t baseFrame) {
  const PartOverlay* drawn = head.overlay(part);
  if (!drawn) throw DataError("the model has no " + part + " to draw");
  const auto sample = head.database().sample(part, sampleFrame);
  if (!sample) throw DataError("the model has no " + part + " sample of frame " + std::to_string(sampleFrame));
  MaskPreview out;
  out.frame = renderBaseFrame(head, baseFrame);
  const PartOverlay overlay(drawn->normalizer(), alpha8);
  OverlayBlend blend;
  blend.grainSd = head.grainSd(part);
  blend.grainSeed = static_cast<uint64_t>(baseFrame);
  blend.sharpen = head.sharpen(part);  // as the 2.5D renderer draws it
  const Pose& pose = head.frame(baseFrame).pose;
  overlay.draw(out.frame, *sample, pose, head.camera(), blend);
  out.seam = seamGradient(out.frame, overlay, pose, head.camera());
  std::vector<cv::Point> on;
  cv::findNonZero(overlay.frameAlpha(out.frame.size(), pose, head.camera()), on);
  const cv::Rect all(0, 0, out.frame.cols, out.frame.rows);
  if (on.empty()) {
    out.region = all;
  } else {
    cv::Rect r = cv::boundingRect(on);
    const int mx = static_cast<int>(r.width * kMaskRegionMargin), my = static_cast<int>(r.height * kMaskRegionMargin);
    out.region = cv::Rect(r.x - mx, r.y - my, r.width + 2 * mx, r.height + 2 * my) & all;
  }
  return out;
}

double meanMaskSeam(const TalkingHead& head, const std::string& part, const cv::Mat& alpha8, int samples) {
  const auto& frames = head.frames();
  if (!head.hasBaseFace() || frames.empty() || samples < 1) return NAN;
  double sum = 0;
  int n = 0;
  for (int i = 0; i < samples; ++i) {
    const ModelFrame& f = frames[static_cast<size_t>(i) * frames.size() / static_cast<size_t>(samples)];
    const double s = previewMask(head, part, alpha8, f.id, head.firstBaseFrame()).seam;
    if (std::isfinite(s)) sum += s, ++n;
  }
  return n > 0 ? sum / n : NAN;
}

}  // namespace thead::core
