#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "BuildStages.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoReader.h"
#include "thead/samples/AlphaMask.h"

namespace thead::core::build {

namespace fs = std::filesystem;

/// The smallest side of a picture x265 encodes, pixels. 16.
constexpr int kMinHevcSide = 16;

void FailureLog::operator()(const std::string& id, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  BatchFailure f{id, message};
  report_.failures.push_back(f);
  ++report_.failed;
  if (onFailure_) onFailure_(f);
}

namespace {

/// The phone segments of a label file in video time: moved by the sentence's A/V offset.
std::vector<catalog::Segment> readSegments(const fs::path& path, Seconds avOffset) {
  LabelTimeline tl = readLabels(path);
  const Tier* phones = tl.phones();
  if (!phones || phones->intervals.empty())
    throw DataError("the labels have no phoneme tier (label the session first: thead session label SESSION)",
                    ErrorContext::inFile(path));
  std::vector<catalog::Segment> out;
  for (const auto& iv : phones->intervals) {
    if (isSilenceLabel(iv.text)) {
      out.push_back({Phoneme::Sil, iv.range});
      continue;
    }
    if (auto p = phonemeFromName(iv.text)) {
      out.push_back({*p, iv.range});
    } else if (auto d = splitDiphthong(iv.text)) {
      TimeRange a = iv.range, b = iv.range;
      a.end = b.begin = iv.range.center();
      out.push_back({(*d)[0], a});
      out.push_back({(*d)[1], b});
    } else {
      throw DataError("\"" + iv.text + "\" is not a phoneme of the thesis alphabet", ErrorContext::inFile(path));
    }
  }
  if (avOffset.count() != 0)
    for (auto& seg : out) seg.range = {seg.range.begin + avOffset, seg.range.end + avOffset};
  return out;
}

}  // namespace

void chooseBaseSentences(std::vector<Item>& items, const BuildModelOptions& options) {
  std::vector<double> seconds;
  double total = 0;
  for (const Item& it : items) {
    const auto& f = it.track.frames;
    const double step = f.size() > 1 ? (f.back().time - f.front().time) / static_cast<double>(f.size() - 1) : 0;
    seconds.push_back(static_cast<double>(f.size()) * step);
    total += seconds.back();
  }
  const double budget = options.baseMinutes * 60;
  if (options.baseMinutes <= 0 || total <= budget) return;
  // A sentence is taken while the crops so far, with it, stay within the budget's share of the
  // session up to its end: a steady share of every stretch of the session.
  double taken = 0, through = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    through += seconds[i];
    items[i].baseCrops = taken + seconds[i] <= budget * through / total + 1e-9;
    if (items[i].baseCrops) taken += seconds[i];
  }
}

/// Head-frame x, y where the ray through an image point meets the plane z = planeZ of the head.
std::optional<glm::dvec2> backProject(const Pose& pose, const CameraIntrinsics& cam, glm::dvec2 px, double planeZ) {
  glm::dvec3 d((px.x - cam.cx) / cam.fx, (px.y - cam.cy) / cam.fy, 1.0);
  // X = R^T F (lambda d - t); F = diag(1, -1, -1).
  const glm::dmat3 rt = glm::transpose(pose.rotation());
  auto F = [](glm::dvec3 v) { return glm::dvec3(v.x, -v.y, -v.z); };
  glm::dvec3 a = rt * F(d), b = rt * F(pose.translationMm);
  if (std::abs(a.z) < 1e-9) return std::nullopt;
  double lambda = (planeZ + b.z) / a.z;
  glm::dvec3 x = lambda * a - b;
  return glm::dvec2(x.x, x.y);
}

std::vector<Item> readSentences(const Session& session, const BuildModelOptions& options, BuildModelReport& report,
                                FailureLog& fail) {
  std::vector<Item> items;
  for (const auto& s : session.sentences()) {
    if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), s.id) == options.only.end())
      continue;
    ++report.sentences;
    try {
      const fs::path csv = session.analysisCsv(s.id);
      if (!fs::exists(csv)) throw IoError("not analysed (run thead analyze first)", ErrorContext::inFile(csv));
      if (s.labels.empty()) throw DataError("no labels (run thead session label first)");
      Item it{&s, readFaceTrackCsv(csv), readSegments(session.resolve(s.labels), session.avOffsetOf(s))};
      items.push_back(std::move(it));
    } catch (const Error& e) {
      fail(s.id, e.what());
    }
  }
  return items;
}

glm::dvec3 partCentre(const HeadModel& head, const std::string& name) {
  const HeadPart* p = head.part(name);
  if (!p) throw DataError("the head model has no part \"" + name + "\"");
  glm::dvec3 lo(1e9), hi(-1e9);
  for (const auto& v : p->vertices) lo = glm::min(lo, v), hi = glm::max(hi, v);
  return 0.5 * (lo + hi);
}

std::vector<PartPlan> planNormalizedParts(const BuildModelInputs& in, const std::vector<Item>& items,
                                          const BuildModelOptions& options) {
  const std::vector<std::string> normalizedParts{parts::kMouth, parts::kEyeLeft, parts::kEyeRight};
  glm::dvec2 mouthOffset(0.0);
  if (options.placeMouth) {
    const glm::dvec3 ml = in.head.landmarkPosition(landmarks::kMouthLeft),
                     mr = in.head.landmarkPosition(landmarks::kMouthRight);
    std::vector<double> dx, dy;
    for (const auto& it : items) {
      int il = it.track.pointIndex(landmarks::kMouthLeft), ir = it.track.pointIndex(landmarks::kMouthRight);
      if (il < 0 || ir < 0) continue;
      for (const auto& f : it.track.frames) {
        if (!f.found || std::isnan(f.points[il].x) || std::isnan(f.points[ir].x)) continue;
        auto a = backProject(f.pose, in.camera, f.points[il], ml.z),
             b = backProject(f.pose, in.camera, f.points[ir], mr.z);
        if (!a || !b) continue;
        glm::dvec2 mid = 0.5 * (*a + *b);
        dx.push_back(mid.x - 0.5 * (ml.x + mr.x));
        dy.push_back(mid.y - 0.5 * (ml.y + mr.y));
      }
    }
    if (!dx.empty()) {
      std::nth_element(dx.begin(), dx.begin() + dx.size() / 2, dx.end());
      std::nth_element(dy.begin(), dy.begin() + dy.size() / 2, dy.end());
      mouthOffset = {dx[dx.size() / 2], dy[dy.size() / 2]};
    }
  }
  std::vector<PartPlan> plans;
  for (const auto& name : normalizedParts) {
    const glm::dvec3 c = partCentre(in.head, name);
    std::vector<double> depths;
    for (const auto& it : items)
      for (const auto& f : it.track.frames)
        if (f.found) depths.push_back(f.pose.toCamera(c).z);
    PartPlan p;
    p.name = name;
    const double res = matchedResolution(in.camera, depths) * options.resolutionScale;
    p.normalizer = std::make_unique<PartNormalizer>(in.head, name, res,
                                                    name == std::string(parts::kMouth) ? mouthOffset : glm::dvec2(0.0));
    p.resampling = options.resampling;
    const PartView& v = p.normalizer->view();
    if (const PartContours* pc = in.contours.find(name)) {
      PartContours shifted = *pc;
      for (auto& q : shifted.inner) q += v.offsetMm;
      for (auto& q : shifted.outer) q += v.offsetMm;
      p.alpha = alphaMask(shifted, v);
    } else {
      p.alpha = cv::Mat(v.height, v.width, CV_32F, cv::Scalar(1.0f));
    }
    p.gridW = std::min(options.pcaGridWidth, v.width);
    p.gridH = std::max(4, static_cast<int>(std::lround(p.gridW * static_cast<double>(v.height) / v.width)));
    p.codec = name == std::string(parts::kMouth) ? options.codec : options.eyeCodec;
    // x265 takes pictures of 16 pixels a side at least (FFmpeg's "Invalid argument" said nothing).
    if (p.codec.kind == SampleCodecKind::Hevc && (v.width < kMinHevcSide || v.height < kMinHevcSide)) {
      char why[240];
      std::snprintf(why, sizeof why,
                    "the %s part would be %dx%d pixels at resolution scale %.2f: the HEVC encoder takes %d a side "
                    "at least (give a larger --resolution-scale, or --codec h264)",
                    name.c_str(), v.width, v.height, options.resolutionScale, kMinHevcSide);
      throw DataError(why);
    }
    if (name != std::string(parts::kMouth)) {
      const glm::dvec3 g = in.head.landmarkPosition(name == std::string(parts::kEyeLeft) ? landmarks::kEyeLeftCentre
                                                                                         : landmarks::kEyeRightCentre);
      p.globeCentre = glm::dvec2(g.x, g.y);
    }
    plans.push_back(std::move(p));
  }
  return plans;
}

cv::Size frameSize(const BuildModelInputs& in, const std::vector<Item>& items) {
  auto reader = VideoReader::open(in.session.resolve(items.front().sentence->video));
  return {reader->info().width, reader->info().height};
}

std::optional<PartPlan> planBaseFace(const BuildModelInputs& in, const std::vector<Item>& items,
                                     const BuildModelOptions& options, cv::Size image) {
  const int imageW = image.width, imageH = image.height;
  const HeadPart* base = in.head.part(parts::kBase);
  if (!base) throw DataError("the head model has no base part");
  const glm::dvec3 centre = partCentre(in.head, parts::kBase);
  double wMax = 0, aboveMax = 0, belowMax = 0, bottomMax = 0;
  int seen = 0;
  for (const auto& it : items)
    for (size_t k = 0; k < it.track.frames.size(); k += 10) {
      const FaceFrame& f = it.track.frames[k];
      if (!f.found) continue;
      glm::dvec2 lo(1e9), hi(-1e9);
      for (const auto& v : base->vertices) {
        glm::dvec2 q = in.camera.project(f.pose.toCamera(v));
        lo = glm::min(lo, q), hi = glm::max(hi, q);
      }
      const glm::dvec2 c = in.camera.project(f.pose.toCamera(centre));
      wMax = std::max(wMax, hi.x - lo.x);
      aboveMax = std::max(aboveMax, c.y - lo.y), belowMax = std::max(belowMax, hi.y - c.y);
      bottomMax = std::max(bottomMax, imageH - c.y);
      if (++seen > 200) break;
    }
  PartPlan b;
  b.name = parts::kBase;
  b.normalized = false;
  const double margin = options.baseMargin;
  b.width = std::min(imageW / 2 * 2, 2 * static_cast<int>(std::ceil(wMax * margin / 2)));
  // Down to the frame's bottom edge where asked: the neck and shoulders come with the base frame
  // instead of the backdrop's, which were another sentence's (a seam at the collar).
  const double below = options.baseToBottom ? std::max(belowMax * 1.1, bottomMax) : belowMax * 1.1;
  b.height = std::min(imageH / 2 * 2, 2 * static_cast<int>(std::ceil((aboveMax * margin + below) / 2)));
  b.cropAbove = std::min(b.height, static_cast<int>(std::lround(aboveMax * margin)));
  b.codec = options.baseCodec;
  if (b.width >= 16 && b.height >= 16) return b;
  return std::nullopt;
}

void writeBackdrop(const BuildModelInputs& in, const std::vector<Item>& items, cv::Size image) {
  const int imageW = image.width, imageH = image.height;
  // Camera noise and small moves averaged out.
  std::vector<cv::Mat> firsts;
  const size_t stride = std::max<size_t>(1, items.size() / 9);
  for (size_t i = 0; i < items.size() && firsts.size() < 9; i += stride) {
    auto r = VideoReader::open(in.session.resolve(items[i].sentence->video));
    if (r->frameCount() < 1 || r->info().width != imageW || r->info().height != imageH) continue;
    cv::Mat f = r->frame(0);
    if (f.channels() == 1) cv::cvtColor(f, f, cv::COLOR_GRAY2BGR);
    firsts.push_back(f);
  }
  fs::create_directories(in.model);
  if (firsts.empty()) return;
  cv::Mat backdrop(imageH, imageW, CV_8UC3);
  std::vector<uint8_t> v(firsts.size());
  for (int y = 0; y < imageH; ++y)
    for (int x = 0; x < imageW * 3; ++x) {
      for (size_t k = 0; k < firsts.size(); ++k) v[k] = firsts[k].ptr<uint8_t>(y)[x];
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      backdrop.ptr<uint8_t>(y)[x] = v[v.size() / 2];
    }
  if (!cv::imwrite((in.model / "backdrop.png").string(), backdrop))
    throw IoError("can't write the backdrop", ErrorContext::inFile(in.model / "backdrop.png"));
}

}  // namespace thead::core::build
