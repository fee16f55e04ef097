// The track filtered over time (binomial taps over runs of found frames), pose estimated again.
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

#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {

void filterTrack(FaceTrack& track, const FaceModel& model, const CameraIntrinsics& camera, int halfWidth) {
  THEAD_ASSERT(halfWidth >= 0 && halfWidth <= 10, "halfWidth must be 0..10");
  if (halfWidth == 0 || track.frames.empty()) return;
  // Binomial weights: C(2h, h + k).
  std::vector<double> w(2 * halfWidth + 1, 1.0);
  for (int i = 1; i <= 2 * halfWidth; ++i) w[i] = w[i - 1] * (2 * halfWidth - i + 1) / i;
  const size_t n = track.frames.size();
  const size_t pts = track.pointNames.size();
  // Where the lips were measured closed the inner lip midpoints stay as measured: a bilabial
  // closes them for one or two frames, and the filter would average the closure with the open
  // frames beside it.
  std::vector<char> innerLip(pts);
  for (size_t p = 0; p < pts; ++p)
    innerLip[p] = track.pointNames[p] == "upper-lip" || track.pointNames[p] == "lower-lip";
  std::vector<std::vector<glm::dvec2>> smoothed(n);
  for (size_t f = 0; f < n; ++f) {
    smoothed[f] = track.frames[f].points;
    if (!track.frames[f].found) continue;
    const bool closed = track.frames[f].mouthHeightPx <= 0;
    for (size_t p = 0; p < pts; ++p) {
      if (closed && innerLip[p]) continue;
      glm::dvec2 acc(0.0);
      double sw = 0;
      // Symmetric window, shrunk to stay inside the run of found frames (no lag at the ends).
      int h = halfWidth;
      for (int k = 1; k <= h; ++k) {
        bool okL =
            f >= static_cast<size_t>(k) && track.frames[f - k].found && !std::isnan(track.frames[f - k].points[p].x);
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

}  // namespace thead::core
