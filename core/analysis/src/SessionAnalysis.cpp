#include "thead/analysis/SessionAnalysis.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"

namespace thead::core {

namespace {

/// The longest run of frames without the face over which tracking carries the last found frame
/// (seconds). Default 0.2.
constexpr double kTrackGapSeconds = 0.2;
/// The longest a point is held from earlier frames (a blink lasts 0.1-0.4 s), seconds. Default 0.6.
constexpr double kHeldSeconds = 0.6;

/// One pass over the video's frames, frame k multiplied by gains[k] (B, G, R) first unless they
/// are 1 (no gains: all 1); onFrame (may be empty) sees each frame as analysed with its result.
FaceTrack analysePass(VideoReader& reader, const FaceModel& model, const CameraIntrinsics& camera,
                      const std::vector<glm::dvec3>& frameGains, int64_t& ns,
                      const std::function<void(const cv::Mat&, const FaceFrame&)>& onFrame = {}) {
  FaceTrack track;
  track.pointNames = analysisPointNames();
  FaceFrame prev;
  const double fps = reader.info().rate.perSecond();
  // Tracking carries the last found frame over a gap of at most kTrackGapSeconds, and points held
  // (a blink) for at most kHeldSeconds; past either the face is found afresh. Without these a long
  // recording kept tracking from a frame minutes old once the head moved (a ten-minute GRID take:
  // the face found in 28% of its frames).
  const int64_t maxGap = std::max<int64_t>(1, std::lround(kTrackGapSeconds * fps));
  const int64_t maxHeld = std::max<int64_t>(1, std::lround(kHeldSeconds * fps));
  int64_t gap = 0, heldFor = 0;
  cv::Mat balanced, last;
  for (int64_t k = 0; k < reader.frameCount(); ++k) {
    cv::Mat img = reader.frame(k);
    auto t0 = std::chrono::steady_clock::now();
    const glm::dvec3 gains =
        static_cast<size_t>(k) < frameGains.size() ? frameGains[static_cast<size_t>(k)] : glm::dvec3(1.0);
    if (gains != glm::dvec3(1.0)) {
      cv::multiply(img, cv::Scalar(gains.x, gains.y, gains.z), balanced);
      img = balanced;
    }
    FaceFrame f = analyzeFrame(img, model, camera, prev.found ? &prev : nullptr, last.empty() ? nullptr : &last);
    // Lost while tracking (a cut, a jump of the head): the frame again, the face found afresh.
    if (!f.found && prev.found) f = analyzeFrame(img, model, camera, nullptr, last.empty() ? nullptr : &last);
    f.colourGains = gains;
    ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    f.frame = k;
    f.time = k / fps;
    heldFor = f.found && (f.flags & face_flags::kHeld) ? heldFor + 1 : 0;
    gap = f.found ? 0 : gap + 1;
    if (f.found) prev = f;
    if (gap > maxGap || heldFor > maxHeld) prev = FaceFrame{}, heldFor = 0;
    if (onFrame) onFrame(img, f);
    img.copyTo(last);
    track.frames.push_back(std::move(f));
  }
  return track;
}

/// The frames of one feature point gathered for its grid of recorded kernels.
struct KernelCandidates {
  struct Candidate {
    glm::dvec2 shape;  ///< the feature's shape in the frame (RecordedKernelOptions)
    cv::Mat area;      ///< float luminance around the point, wide enough to search and cut
    glm::dvec2 point;  ///< the analysed point, in area pixels
  };
  std::string point;
  std::vector<Candidate> candidates;
};

/// The q-quantile (0..1) of values; 0 for none.
double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// Grows one point's grid (see RecordedKernelOptions); returns the kernels added.
int growGrid(FaceModel& model, KernelCandidates& kc, int binsX, int binsY, const RecordedKernelOptions& o, int radius,
             RecordedKernelReport& report) {
  auto& cs = kc.candidates;
  std::vector<double> xs, ys;
  for (const auto& c : cs) xs.push_back(c.shape.x), ys.push_back(c.shape.y);
  const int nodes = binsX * binsY;
  std::vector<std::vector<size_t>> members(nodes);
  {
    // Equal counts per bin by rank (ties -- GRID's many closed mouths -- split by frame order).
    auto ranks = [&](const std::vector<double>& v, int bins) {
      std::vector<size_t> order(v.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
      std::vector<int> bin(v.size());
      for (size_t r = 0; r < order.size(); ++r) bin[order[r]] = static_cast<int>(r * bins / order.size());
      return bin;
    };
    const auto bx = ranks(xs, binsX), by = ranks(ys, binsY);
    for (size_t i = 0; i < cs.size(); ++i) members[bx[i] * binsY + by[i]].push_back(i);
  }
  // At most candidatesPerNode frames a node, spread over its frames.
  std::vector<size_t> tried;
  for (auto& m : members) {
    if (static_cast<int>(m.size()) > o.candidatesPerNode) {
      std::vector<size_t> kept;
      for (int k = 0; k < o.candidatesPerNode; ++k) kept.push_back(m[m.size() * k / o.candidatesPerNode]);
      m = kept;
    }
    tried.insert(tried.end(), m.begin(), m.end());
  }
  // Each tried frame's best match so far by the kernels held.
  std::vector<KernelMatch> best(cs.size());
  auto matchAll = [&](const FaceModel::Kernel& k) {
    for (size_t i : tried) {
      KernelMatch m = matchKernel(cs[i].area, k, cs[i].point, radius);
      if (m.ncc > best[i].ncc) best[i] = m;
    }
  };
  for (const auto& k : model.kernels)
    if (k.point == kc.point) matchAll(k);
  std::vector<bool> filled(nodes, false);
  int added = 0;
  // Each node's typical shape: the median of its frames' (per axis).
  std::vector<glm::dvec2> centre(nodes, glm::dvec2(0.0));
  for (int b = 0; b < nodes; ++b) {
    std::vector<double> bx, by;
    for (size_t i : members[b]) bx.push_back(cs[i].shape.x), by.push_back(cs[i].shape.y);
    if (!bx.empty()) centre[b] = {quantileOf(bx, 0.5), quantileOf(by, 0.5)};
  }
  // Spread of the shapes per axis (10th to 90th percentile), to weigh a distance between shapes.
  const glm::dvec2 spread(std::max(1e-6, quantileOf(xs, 0.9) - quantileOf(xs, 0.1)),
                          std::max(1e-6, quantileOf(ys, 0.9) - quantileOf(ys, 0.1)));
  for (;;) {
    // The node whose frames the kernels held match best; of its frames matched at minNcc, the
    // one nearest the node's typical shape.
    int node = -1;
    double top = o.minNcc;
    for (int b = 0; b < nodes; ++b) {
      if (filled[b]) continue;
      for (size_t i : members[b])
        if (best[i].ncc >= top) top = best[i].ncc, node = b;
    }
    if (node < 0) break;
    size_t at = 0;
    double nearest = 1e18;
    for (size_t i : members[node]) {
      const double dist = glm::length((cs[i].shape - centre[node]) / spread);
      if (best[i].ncc >= o.minNcc && dist < nearest) nearest = dist, at = i;
    }
    filled[node] = true;
    const auto& c = cs[at];
    cv::Rect r = model.kernelRect(kc.point, best[at].point);
    if ((r & cv::Rect(0, 0, c.area.cols, c.area.rows)) != r) continue;
    // The node's frames matched at minNcc nearest its typical shape (up to averaged of them),
    // each shifted (sub-pixel) to put its matched point where the chosen frame's is, averaged:
    // one frame's match error would stay in the kernel as a bias.
    std::vector<std::pair<double, size_t>> near;
    for (size_t i : members[node])
      if (best[i].ncc >= o.minNcc) near.push_back({glm::length((cs[i].shape - centre[node]) / spread), i});
    std::sort(near.begin(), near.end());
    if (static_cast<int>(near.size()) > o.averaged) near.resize(static_cast<size_t>(o.averaged));
    cv::Mat sum = cv::Mat::zeros(r.size(), CV_32F), shifted;
    for (const auto& [dist, i] : near) {
      const glm::dvec2 t = best[at].point - best[i].point;
      cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, t.x, 0, 1, t.y);
      cv::warpAffine(cs[i].area, shifted, m, cs[i].area.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      sum += shifted(r);
    }
    sum /= static_cast<double>(near.size());
    FaceModel::Kernel k{kc.point, sum, best[at].point - glm::dvec2(r.x, r.y), c.shape};
    model.kernels.push_back(k);
    ++added;
    matchAll(model.kernels.back());
  }
  for (int b = 0; b < nodes; ++b)
    if (!filled[b]) ++(members[b].empty() ? report.emptyNodes : report.unmatchedNodes);
  return added;
}

}  // namespace

bool RecordedKernelOptions::isValid(std::string* why) const {
  auto fail = [&](const char* w) {
    if (why) *why = w;
    return false;
  };
  if (sentences < 1) return fail("sentences must be at least 1");
  if (mouthWidths < 0 || mouthHeights < 0 || eyeOpenings < 0)
    return fail("the kernel grids cannot have a negative size");
  if (!(minNcc > 0 && minNcc < 1)) return fail("minNcc must lie in (0, 1)");
  if (candidatesPerNode < 1) return fail("candidatesPerNode must be at least 1");
  if (averaged < 1) return fail("averaged must be at least 1");
  return true;
}

RecordedKernelReport addRecordedKernels(FaceModel& model, const Session& session, const CameraIntrinsics& camera,
                                        const RecordedKernelOptions& o, ProgressSink& progress) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("recorded kernels: " + why);
  RecordedKernelReport report;
  const auto& sentences = session.sentences();
  if (sentences.empty() || model.kernels.empty()) return report;
  const std::vector<std::string>& names = analysisPointNames();
  const std::vector<std::string> points = {"mouth-left",     "mouth-right",     "eye-left-outer",
                                           "eye-left-inner", "eye-right-inner", "eye-right-outer"};
  std::vector<KernelCandidates> kcs;
  std::vector<size_t> index;  // each point's place in names
  for (const auto& p : points) {
    kcs.push_back({p, {}});
    index.push_back(static_cast<size_t>(std::find(names.begin(), names.end(), p) - names.begin()));
  }
  // The search radius of tracking (analyzeFrame: 0.15 of the inner eye-corner distance).
  const int radius = std::max(3, static_cast<int>(std::lround(0.15 * model.innerEyeDistancePx)));
  const size_t n = std::min(sentences.size(), static_cast<size_t>(o.sentences));
  cv::Mat grey, fl;
  for (size_t j = 0; j < n; ++j) {
    if (progress.cancelRequested()) {
      report.cancelled = true;
      return report;
    }
    progress.report(0.9 * j / n, "cutting kernels from the recording");
    const Sentence& s = sentences[j * sentences.size() / n];
    auto reader = VideoReader::open(session.resolve(s.video));
    int64_t ns = 0;
    analysePass(*reader, model, camera, {}, ns, [&](const cv::Mat& img, const FaceFrame& f) {
      ++report.frames;
      if (!f.found || (f.flags & (face_flags::kHeld | face_flags::kMouthLost))) return;
      const double d = glm::length(f.points[1] - f.points[2]);  // inner eye corners
      if (!(d > 0)) return;
      cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
      grey.convertTo(fl, CV_32F);
      for (size_t q = 0; q < points.size(); ++q) {
        const glm::dvec2 p = f.points[index[q]];
        if (std::isnan(p.x)) continue;
        cv::Rect r = model.kernelRect(points[q], p);
        r.x -= radius + 1, r.y -= radius + 1, r.width += 2 * radius + 2, r.height += 2 * radius + 2;
        if ((r & cv::Rect(0, 0, fl.cols, fl.rows)) != r) continue;
        const bool mouth = q < 2;
        const glm::dvec2 shape =
            mouth ? glm::dvec2(f.mouthWidthPx / d, f.mouthHeightPx / d) : glm::dvec2(f.eyeHeightMm, 0.0);
        if (std::isnan(shape.x) || std::isnan(shape.y)) continue;
        kcs[q].candidates.push_back({shape, fl(r).clone(), p - glm::dvec2(r.x, r.y)});
      }
    });
  }
  for (size_t q = 0; q < kcs.size(); ++q) {
    const bool mouth = q < 2;
    if (mouth ? o.mouthWidths * o.mouthHeights == 0 : o.eyeOpenings == 0) continue;
    const int added =
        growGrid(model, kcs[q], mouth ? o.mouthWidths : o.eyeOpenings, mouth ? o.mouthHeights : 1, o, radius, report);
    (mouth ? report.mouthKernels : report.eyeKernels) += added;
  }
  progress.report(1.0, "cutting kernels from the recording");
  return report;
}

SessionFaceModel trainSessionFaceModel(const FaceModelInputs& in, const RecordedKernelOptions& kernels,
                                       ProgressSink& progress) {
  AnalysisTraining training = in.training;
  training.sampleRegions(in.session);
  SessionFaceModel out;
  out.model = FaceModel::train(training, in.posePoints);
  out.kernels = addRecordedKernels(out.model, in.session, in.camera, kernels, progress);
  return out;
}

int64_t framesWithMouth(const FaceTrack& t) {
  int64_t n = 0;
  for (const auto& f : t.frames) n += f.found && !(f.flags & face_flags::kMouthLost);
  return n;
}

glm::dvec3 whiteBalanceGains(const FaceTrack& track, const FaceModel& model, size_t first, size_t count) {
  const glm::dvec3 one(1.0);
  if (std::isnan(model.skinReferenceBgr.x)) return one;
  std::array<std::vector<double>, 3> ch;
  const size_t end = count == 0 ? track.frames.size() : std::min(track.frames.size(), first + count);
  for (size_t i = first; i < end; ++i) {
    const FaceFrame& f = track.frames[i];
    if (f.found && !std::isnan(f.skinBgr.x))
      for (int k = 0; k < 3; ++k) ch[k].push_back(f.skinBgr[k] / f.colourGains[k]);  // as recorded
  }
  if (ch[0].size() < 5) return one;
  glm::dvec3 g;
  for (int k = 0; k < 3; ++k) {
    std::nth_element(ch[k].begin(), ch[k].begin() + ch[k].size() / 2, ch[k].end());
    const double recorded = ch[k][ch[k].size() / 2];
    g[k] = recorded > 8 ? std::clamp(model.skinReferenceBgr[k] / recorded, 0.5, 2.0) : 1.0;
  }
  return g;
}

std::vector<glm::dvec3> blockWhiteBalance(const FaceTrack& track, const FaceModel& model, int blockFrames) {
  THEAD_ASSERT(blockFrames > 0, "blocks of at least one frame");
  const size_t n = track.frames.size(), b = static_cast<size_t>(blockFrames);
  if (n == 0) return {};
  const glm::dvec3 whole = whiteBalanceGains(track, model);
  std::vector<glm::dvec3> logGain;  // per block
  for (size_t first = 0; first < n; first += b) {
    size_t measured = 0;
    for (size_t i = first; i < std::min(n, first + b); ++i)
      measured += track.frames[i].found && !std::isnan(track.frames[i].skinBgr.x);
    logGain.push_back(glm::log(measured >= 5 ? whiteBalanceGains(track, model, first, b) : whole));
  }
  std::vector<glm::dvec3> out(n);
  for (size_t i = 0; i < n; ++i) {
    // Position among the block centres (block j's centre at j * b + (b - 1) / 2).
    const double x = (static_cast<double>(i) - 0.5 * (b - 1)) / b;
    const size_t j = static_cast<size_t>(std::clamp(std::floor(x), 0.0, static_cast<double>(logGain.size() - 1)));
    const size_t j1 = std::min(j + 1, logGain.size() - 1);
    const double t = std::clamp(x - static_cast<double>(j), 0.0, 1.0);
    out[i] = glm::exp(logGain[j] * (1 - t) + logGain[j1] * t);
  }
  return out;
}

bool VideoAnalysisOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (colourBlockFrames < 1) return bad("a colour block spans at least one frame");
  if (filterHalfWidth < 0 || filterHalfWidth > 10) return bad("the temporal filter's half width must be 0..10 frames");
  return true;
}

VideoAnalysisResult analyzeVideo(const std::filesystem::path& video, const FaceModel& model,
                                 const CameraIntrinsics& camera, const VideoAnalysisOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw DataError("video analysis options: " + why);
  checkFaceCascade(model);
  auto reader = VideoReader::open(video);
  int64_t ns = 0;
  FaceTrack track = analysePass(*reader, model, camera, {}, ns);
  // A sentence lit otherwise than the training frames (another day, warmer light), or whose
  // light changes as it goes, moves the colours out of their classes: white-balance its frames
  // to the training skin, block by block, and analyse them again, keeping the pass that finds
  // more frames with their mouth.
  const std::vector<glm::dvec3> gains = blockWhiteBalance(track, model, options.colourBlockFrames);
  auto off = [](glm::dvec3 g) {
    return std::max({std::abs(std::log(g.x)), std::abs(std::log(g.y)), std::abs(std::log(g.z))});
  };
  double worst = 0;
  for (const auto& g : gains) worst = std::max(worst, off(g));
  if (options.whiteBalanceTolerance >= 0 && worst > options.whiteBalanceTolerance) {
    FaceTrack balanced = analysePass(*reader, model, camera, gains, ns);
    balanced.colourGains = whiteBalanceGains(track, model);
    if (framesWithMouth(balanced) > framesWithMouth(track)) track = std::move(balanced);
  }
  filterTrack(track, model, camera, options.filterHalfWidth);
  VideoAnalysisResult r;
  for (const auto& f : track.frames) r.found += f.found;
  r.foundWithMouth = framesWithMouth(track);
  r.whiteBalanced = track.colourGains != glm::dvec3(1.0);
  r.secondsAnalysing = ns * 1e-9;
  r.track = std::move(track);
  return r;
}

SessionCamera sessionCamera(const Session& session) {
  SessionCamera out;
  if (!session.calibration().empty()) {
    const std::filesystem::path file = session.resolve(session.calibration());
    if (std::filesystem::exists(file)) {
      out.camera = readCalibration(file);
      return out;
    }
    out.note = "the camera calibration " + file.string() + " is missing: ";
  } else {
    out.note = "no camera calibration: ";
  }
  if (session.sentences().empty())
    throw DataError("the session has no sentences", ErrorContext::inFile(session.manifestPath()));
  const auto reader = VideoReader::open(session.resolve(session.sentences().front().video));
  out.camera = CameraIntrinsics::talentDefault(reader->info().width, reader->info().height);
  out.assumed = true;
  out.note += "assuming a 26-degree field of view";
  return out;
}

SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure) {
  std::atomic<int64_t> frames{0}, found{0}, ns{0}, withMouth{0}, balanced{0};
  const auto root = session.root();
  const SessionLayout files = session.layout();
  std::filesystem::create_directories(files.analysisDir());
  auto work = [&](Sentence& s) -> StepOutcome {
    const VideoAnalysisResult v = analyzeVideo(root / s.video, model, camera);
    const FaceTrack& track = v.track;
    ns += static_cast<int64_t>(v.secondsAnalysing * 1e9);
    const int64_t ok = v.found;
    withMouth += v.foundWithMouth;
    const bool wb = v.whiteBalanced;
    balanced += wb;
    writeFaceTrackCsv(track, files.analysisCsv(s.id));
    frames += static_cast<int64_t>(track.frames.size());
    found += ok;
    char gains[96] = "";
    if (wb)
      std::snprintf(gains, sizeof gains, " (white-balanced: gains B %.2f G %.2f R %.2f)", track.colourGains.x,
                    track.colourGains.y, track.colourGains.z);
    return StepOutcome::success(std::to_string(ok) + " of " + std::to_string(track.frames.size()) + " frames found" +
                                gains);
  };
  SessionAnalysisReport r;
  r.batch = runBatch(session, "analyze", work, options, progress, onFailure);
  r.frames = frames.load();
  r.found = found.load();
  r.foundWithMouth = withMouth.load();
  r.whiteBalanced = balanced.load();
  r.secondsAnalysing = ns.load() * 1e-9;
  return r;
}

}  // namespace thead::core
