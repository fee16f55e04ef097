#include "thead/database/BuildModel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "Catalog.h"
#include "Sqlite.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/ModelDatabase.h"
#include "thead/speech/FrameAcoustics.h"
#include "thead/speech/Markup.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoReader.h"
#include "thead/samples/AlphaMask.h"
#include "thead/samples/Pca.h"

namespace thead::core {

namespace fs = std::filesystem;

bool BuildModelOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string w;
  if (!codec.isValid(&w)) return bad("codec: " + w);
  if (!baseCodec.isValid(&w)) return bad("base-face codec: " + w);
  if (!eyeCodec.isValid(&w)) return bad("eye codec: " + w);
  if (jobs < 0) return bad("jobs must be 0 (one per core) or more");
  if (!(resolutionScale > 0.1 && resolutionScale <= 4)) return bad("the resolution scale must be between 0.1 and 4");
  if (poseOutlierDeg < 0) return bad("the pose-outlier threshold must be 0 (off) or positive");
  if (!(keepVariance > 0 && keepVariance <= 1)) return bad("the PCA variance to keep must be in (0, 1]");
  if (maxComponents < 1) return bad("keep at least one PCA component");
  if (pcaGridWidth < 4 || pcaGridWidth > 128) return bad("the PCA grid width must be between 4 and 128");
  if (visemeLevel < 0 || visemeLevel > 4) return bad("the viseme level must be between 0 and 4");
  return true;
}

std::string BuildModelReport::summary() const {
  char b[256];
  std::snprintf(b, sizeof b, "build-db: %d of %d sentences (%d extracted, %d resumed, %d failed), %lld frames (%lld pose outliers discarded), %lld samples in %.1f s%s",
                built + resumed, sentences, built, resumed, failed, static_cast<long long>(frames), static_cast<long long>(poseOutliers),
                static_cast<long long>(samples), seconds, cancelled ? " (cancelled)" : "");
  std::string out = b;
  if (expressions) out += "; " + std::to_string(expressions) + " expression segment" + (expressions > 1 ? "s" : "");
  if (withoutAcoustics) out += "; " + std::to_string(withoutAcoustics) + " without acoustics (their sound could not be decoded)";
  return out;
}

namespace {

/// The sound of a sentence's frames (FrameAcoustics at each frame's time less the sentence's A/V
/// offset: what was heard while the frame was filmed). Throws what decoding throws.
std::vector<FrameAcoustics::Vector> sentenceAcoustics(const Session& session, const Sentence& s, const std::vector<double>& times) {
  const AudioBuffer audio = decodeAudio(session.resolve(s.audio.empty() ? s.video : s.audio));
  const double offset = session.avOffsetOf(s).count();
  std::vector<double> at;
  for (double t : times) at.push_back(t - offset);
  return frameAcoustics(audio, at).frames;
}

// ---- the per-sentence extraction file (MODEL/.build/ID.bin) ----
constexpr uint32_t kBuildMagic = 0x54484232;  // "THB2"

struct ExtractedSample {
  bool key = false;
  std::vector<uint8_t> bytes;
  float psnr = 0;
  std::vector<float> pcaInput;
  int32_t cropX = 0, cropY = 0;
};

struct ExtractedFrame {
  int64_t frame = 0;
  double time = 0, confidence = 0;
  double pose[6] = {0, 0, 0, 0, 0, 0};
  double widthMm = 0, upperMm = 0, lowerMm = 0, openingMm = 0, eyeMm = 0;
};

struct Extracted {
  std::vector<ExtractedFrame> frames;
  std::vector<catalog::Segment> segments;
  std::vector<std::vector<ExtractedSample>> parts;  // by part, one per frame
};

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    buf_.insert(buf_.end(), p, p + sizeof(T));
  }
  template <class T>
  void putVec(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    const char* p = reinterpret_cast<const char*>(v.data());
    buf_.insert(buf_.end(), p, p + v.size() * sizeof(T));
  }
  const std::vector<char>& bytes() const { return buf_; }

 private:
  std::vector<char> buf_;
};

class Reader {
 public:
  Reader(const std::vector<char>& b, fs::path p) : b_(b), path_(std::move(p)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> getVec() {
    auto n = get<uint64_t>();
    need(n * sizeof(T));
    std::vector<T> v(n);
    std::memcpy(v.data(), b_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }

 private:
  void need(size_t n) {
    if (pos_ + n > b_.size()) throw DataError("truncated extraction file", ErrorContext::inFile(path_));
  }
  const std::vector<char>& b_;
  fs::path path_;
  size_t pos_ = 0;
};

void saveExtracted(const Extracted& e, const fs::path& path) {
  Writer w;
  w.put(kBuildMagic);
  w.putVec(e.frames);
  w.put<uint64_t>(e.segments.size());
  for (const auto& s : e.segments) w.put<int32_t>(index(s.phoneme)), w.put(s.range.begin.count()), w.put(s.range.end.count());
  w.put<uint64_t>(e.parts.size());
  for (const auto& p : e.parts) {
    w.put<uint64_t>(p.size());
    for (const auto& s : p) {
      w.put<uint8_t>(s.key), w.putVec(s.bytes), w.put(s.psnr), w.putVec(s.pcaInput), w.put(s.cropX), w.put(s.cropY);
    }
  }
  fs::path tmp = path;
  tmp += ".part";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(w.bytes().data(), static_cast<std::streamsize>(w.bytes().size()));
    if (!f) throw IoError("cannot write the extraction file", ErrorContext::inFile(tmp));
  }
  fs::rename(tmp, path);
}

Extracted loadExtracted(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw IoError("cannot read the extraction file", ErrorContext::inFile(path));
  std::vector<char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  Reader r(b, path);
  if (r.get<uint32_t>() != kBuildMagic) throw DataError("not an extraction file", ErrorContext::inFile(path));
  Extracted e;
  e.frames = r.getVec<ExtractedFrame>();
  auto ns = r.get<uint64_t>();
  for (uint64_t i = 0; i < ns; ++i) {
    catalog::Segment s;
    s.phoneme = static_cast<Phoneme>(r.get<int32_t>());
    double b0 = r.get<double>(), b1 = r.get<double>();
    s.range = TimeRange{Seconds(b0), Seconds(b1)};
    e.segments.push_back(s);
  }
  auto np = r.get<uint64_t>();
  e.parts.resize(np);
  for (auto& p : e.parts) {
    auto n = r.get<uint64_t>();
    p.resize(n);
    for (auto& s : p) {
      s.key = r.get<uint8_t>() != 0;
      s.bytes = r.getVec<uint8_t>();
      s.psnr = r.get<float>();
      s.pcaInput = r.getVec<float>();
      s.cropX = r.get<int32_t>();
      s.cropY = r.get<int32_t>();
    }
  }
  return e;
}

/// The phone segments of a label file in video time: moved by the sentence's A/V offset.
std::vector<catalog::Segment> readSegments(const fs::path& path, Seconds avOffset) {
  LabelTimeline tl = readLabels(path);
  const Tier* phones = tl.phones();
  if (!phones || phones->intervals.empty())
    throw DataError("the labels have no phoneme tier (label the session first: thead session label SESSION)", ErrorContext::inFile(path));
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

/// For each frame, whether its head angles jump more than limitDeg from the median of its
/// neighbours (five on each side).
std::vector<char> poseOutliers(const std::vector<ExtractedFrame>& frames, double limitDeg) {
  std::vector<char> out(frames.size(), 0);
  if (limitDeg <= 0) return out;
  const int n = static_cast<int>(frames.size());
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3 && !out[i]; ++a) {
      std::vector<double> v;
      for (int k = std::max(0, i - 5); k <= std::min(n - 1, i + 5); ++k)
        if (k != i) v.push_back(frames[k].pose[a]);
      if (v.size() < 4) continue;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      if (std::abs(frames[i].pose[a] - v[v.size() / 2]) > limitDeg) out[i] = 1;
    }
  }
  return out;
}

/// The geometric mouth features in the normalized (frontal) frame, §2.6.5: the analysis's
/// points back-projected with the frame's pose onto the depth the model gives each of them --
/// width between the corners, the y of the outer upper and lower lip midpoints, and the opening
/// between the inner ones (head-frame mm). NaN where a point was not found.
void mouthFeatures(const FaceTrack& track, const FaceFrame& f, const HeadModel& head, const CameraIntrinsics& camera,
                   ExtractedFrame& out) {
  auto at = [&](const char* name) -> std::optional<glm::dvec2> {
    int i = track.pointIndex(name);
    if (i < 0 || i >= static_cast<int>(f.points.size()) || std::isnan(f.points[i].x)) return std::nullopt;
    return backProject(f.pose, camera, f.points[i], head.landmarkPosition(name).z);
  };
  auto l = at(landmarks::kMouthLeft), r = at(landmarks::kMouthRight);
  auto uo = at(landmarks::kUpperLipOuter), lo = at(landmarks::kLowerLipOuter);
  auto ui = at(landmarks::kUpperLip), li = at(landmarks::kLowerLip);
  out.widthMm = l && r ? glm::length(*l - *r) : NAN;
  out.upperMm = uo ? uo->y : NAN;
  out.lowerMm = lo ? lo->y : NAN;
  out.openingMm = ui && li ? std::max(0.0, ui->y - li->y) : NAN;
}

/// The lid opening (mm) in a normalized eye sample: down the column through the globe centre,
/// the run of pixels around the centre that are far in colour from the lids' skin (sclera, iris,
/// pupil, lashes), the skin taken from bands 7-9 mm above and below the centre. 0 for a closed
/// eye.
double eyeOpeningMm(const cv::Mat& sample, const PartView& view, glm::dvec2 centreMm) {
  const glm::dvec2 c = view.toPixel(centreMm + view.offsetMm);
  const int cx = static_cast<int>(c.x), cy = static_cast<int>(c.y);
  const int band0 = static_cast<int>(std::lround(7 * view.pxPerMm)), band1 = static_cast<int>(std::lround(9 * view.pxPerMm));
  if (cx < 1 || cx + 1 >= sample.cols || cy - band1 < 0 || cy + band1 >= sample.rows) return NAN;
  std::vector<cv::Vec3f> rows(sample.rows);
  for (int y = 0; y < sample.rows; ++y) {
    cv::Vec3f v(0, 0, 0);
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Vec3b& p = sample.at<cv::Vec3b>(y, cx + dx);
      v += cv::Vec3f(p[0], p[1], p[2]) / 3.f;
    }
    rows[y] = v;
  }
  std::vector<float> ch[3];
  for (int y = cy - band1; y <= cy + band1; ++y)
    if (std::abs(y - cy) >= band0)
      for (int k = 0; k < 3; ++k) ch[k].push_back(rows[y][k]);
  cv::Vec3f skin;
  for (int k = 0; k < 3; ++k) {
    std::nth_element(ch[k].begin(), ch[k].begin() + ch[k].size() / 2, ch[k].end());
    skin[k] = ch[k][ch[k].size() / 2];
  }
  auto eye = [&](int y) { return cv::norm(rows[y] - skin) > 40.0; };
  int y0 = -1;
  for (int d = 0; d <= 2 && y0 < 0; ++d)
    for (int y : {cy - d, cy + d})
      if (y0 < 0 && eye(y)) y0 = y;
  if (y0 < 0) return 0;
  int a = y0, b = y0;
  while (a - 1 > cy - band0 && eye(a - 1)) --a;
  while (b + 1 < cy + band0 && eye(b + 1)) ++b;
  return (b - a + 1) / view.pxPerMm;
}

/// A session's frame rate text ("25", "30000/1001") in frames per second; 0 if unknown.
double frameRateOf(const std::string& text) {
  try {
    const size_t slash = text.find('/');
    const double num = std::stod(text.substr(0, slash));
    const double den = slash == std::string::npos ? 1.0 : std::stod(text.substr(slash + 1));
    return den > 0 ? num / den : 0.0;
  } catch (const std::exception&) {
    return 0.0;
  }
}

struct PartPlan {
  std::string name;
  bool normalized = true;
  std::unique_ptr<PartNormalizer> normalizer;
  cv::Mat alpha;
  int gridW = 0, gridH = 0;
  int width = 0, height = 0;  // base crops
  SampleCodecOptions codec;
  std::optional<glm::dvec2> globeCentre;  // eye parts: where the lid opening is measured (head-frame x, y)
};

}  // namespace

BuildModelReport buildModel(const Session& session, const CameraIntrinsics& camera, const HeadModel& head,
                            const MaskContours& contours, const fs::path& outDir, const BuildModelOptions& options,
                            ProgressSink& progress, const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  if (!options.isValid(&why)) throw DataError("build-db options: " + why);
  const auto start = std::chrono::steady_clock::now();
  BuildModelReport report;
  std::mutex failMutex;
  auto fail = [&](const std::string& id, const std::string& message) {
    std::lock_guard<std::mutex> lock(failMutex);
    BatchFailure f{id, message};
    report.failures.push_back(f);
    ++report.failed;
    if (onFailure) onFailure(f);
  };

  // 1. The sentences with an analysis and phoneme labels.
  struct Item {
    const Sentence* sentence;
    FaceTrack track;
    std::vector<catalog::Segment> segments;
  };
  std::vector<Item> items;
  for (const auto& s : session.sentences()) {
    if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), s.id) == options.only.end()) continue;
    ++report.sentences;
    try {
      fs::path csv = session.root() / "analysis" / (s.id + ".csv");
      if (!fs::exists(csv)) throw IoError("not analysed (run thead analyze first)", ErrorContext::inFile(csv));
      if (s.labels.empty()) throw DataError("no labels (run thead session label first)");
      Item it{&s, readFaceTrackCsv(csv), readSegments(session.resolve(s.labels), session.avOffsetOf(s))};
      items.push_back(std::move(it));
    } catch (const Error& e) {
      fail(s.id, e.what());
    }
  }
  if (items.empty()) throw DataError("no sentence of the session can go into a model" + (report.failures.empty() ? std::string() : ": " + report.failures.front().message));
  progress.report(0.01, "planning");

  // 2. Resolution and placement of each normalized part, from the analysed poses.
  const std::vector<std::string> normalizedParts{parts::kMouth, parts::kEyeLeft, parts::kEyeRight};
  auto partCentre = [&](const std::string& name) {
    const HeadPart* p = head.part(name);
    if (!p) throw DataError("the head model has no part \"" + name + "\"");
    glm::dvec3 lo(1e9), hi(-1e9);
    for (const auto& v : p->vertices) lo = glm::min(lo, v), hi = glm::max(hi, v);
    return 0.5 * (lo + hi);
  };
  glm::dvec2 mouthOffset(0.0);
  if (options.placeMouth) {
    const glm::dvec3 ml = head.landmarkPosition(landmarks::kMouthLeft), mr = head.landmarkPosition(landmarks::kMouthRight);
    std::vector<double> dx, dy;
    for (const auto& it : items) {
      int il = it.track.pointIndex(landmarks::kMouthLeft), ir = it.track.pointIndex(landmarks::kMouthRight);
      if (il < 0 || ir < 0) continue;
      for (const auto& f : it.track.frames) {
        if (!f.found || std::isnan(f.points[il].x) || std::isnan(f.points[ir].x)) continue;
        auto a = backProject(f.pose, camera, f.points[il], ml.z), b = backProject(f.pose, camera, f.points[ir], mr.z);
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
    const glm::dvec3 c = partCentre(name);
    std::vector<double> depths;
    for (const auto& it : items)
      for (const auto& f : it.track.frames)
        if (f.found) depths.push_back(f.pose.toCamera(c).z);
    PartPlan p;
    p.name = name;
    const double res = matchedResolution(camera, depths) * options.resolutionScale;
    p.normalizer = std::make_unique<PartNormalizer>(head, name, res, name == std::string(parts::kMouth) ? mouthOffset : glm::dvec2(0.0));
    const PartView& v = p.normalizer->view();
    if (const PartContours* pc = contours.find(name)) {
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
    if (name != std::string(parts::kMouth)) {
      const glm::dvec3 g = head.landmarkPosition(name == std::string(parts::kEyeLeft) ? landmarks::kEyeLeftCentre : landmarks::kEyeRightCentre);
      p.globeCentre = glm::dvec2(g.x, g.y);
    }
    plans.push_back(std::move(p));
  }
  // The base-face crop: the projected base part's extent at the median pose, kept fixed.
  int imageW = 0, imageH = 0;
  if (options.baseFace) {
    auto reader = VideoReader::open(session.resolve(items.front().sentence->video));
    imageW = reader->info().width, imageH = reader->info().height;
    const HeadPart* base = head.part(parts::kBase);
    if (!base) throw DataError("the head model has no base part");
    double wMax = 0, hMax = 0;
    int seen = 0;
    for (const auto& it : items)
      for (size_t k = 0; k < it.track.frames.size(); k += 10) {
        const FaceFrame& f = it.track.frames[k];
        if (!f.found) continue;
        glm::dvec2 lo(1e9), hi(-1e9);
        for (const auto& v : base->vertices) {
          glm::dvec2 q = camera.project(f.pose.toCamera(v));
          lo = glm::min(lo, q), hi = glm::max(hi, q);
        }
        wMax = std::max(wMax, hi.x - lo.x), hMax = std::max(hMax, hi.y - lo.y);
        if (++seen > 200) break;
      }
    PartPlan b;
    b.name = parts::kBase;
    b.normalized = false;
    b.width = std::min(imageW / 2 * 2, 2 * static_cast<int>(std::ceil(wMax * 1.1 / 2)));
    b.height = std::min(imageH / 2 * 2, 2 * static_cast<int>(std::ceil(hMax * 1.1 / 2)));
    b.codec = options.baseCodec;
    if (b.width >= 16 && b.height >= 16) plans.push_back(std::move(b));
    // The backdrop around the crops: the per-pixel median of the first frames of up to nine
    // sentences spread over the session (camera noise and small moves averaged out).
    std::vector<cv::Mat> firsts;
    const size_t stride = std::max<size_t>(1, items.size() / 9);
    for (size_t i = 0; i < items.size() && firsts.size() < 9; i += stride) {
      auto r = VideoReader::open(session.resolve(items[i].sentence->video));
      if (r->frameCount() < 1 || r->info().width != imageW || r->info().height != imageH) continue;
      cv::Mat f = r->frame(0);
      if (f.channels() == 1) cv::cvtColor(f, f, cv::COLOR_GRAY2BGR);
      firsts.push_back(f);
    }
    fs::create_directories(outDir);
    cv::Mat backdrop(imageH, imageW, CV_8UC3);
    std::vector<uint8_t> v(firsts.size());
    for (int y = 0; y < imageH; ++y)
      for (int x = 0; x < imageW * 3; ++x) {
        for (size_t k = 0; k < firsts.size(); ++k) v[k] = firsts[k].ptr<uint8_t>(y)[x];
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        backdrop.ptr<uint8_t>(y)[x] = v[v.size() / 2];
      }
    if (!firsts.empty() && !cv::imwrite((outDir / "backdrop.png").string(), backdrop))
      throw IoError("can't write the backdrop", ErrorContext::inFile(outDir / "backdrop.png"));
  }

  const glm::dvec3 baseCentre = options.baseFace ? partCentre(parts::kBase) : glm::dvec3(0.0);

  // 3. Extraction by parallel jobs, each sentence into MODEL/.build/ID.bin (resumable).
  const fs::path work = outDir / ".build";
  fs::create_directories(work);
  fs::create_directories(outDir / "parts");
  fs::create_directories(outDir / "masks");
  std::atomic<size_t> next{0};
  std::atomic<int> finished{0};
  std::atomic<int> built{0}, resumed{0};
  std::vector<char> ok(items.size(), 0);
  std::mutex progressMutex;
  auto extract = [&](const Item& it) {
    Extracted e;
    e.segments = it.segments;
    e.parts.resize(plans.size());
    auto reader = VideoReader::open(session.resolve(it.sentence->video));
    std::vector<std::unique_ptr<SampleEncoder>> enc;
    std::vector<std::unique_ptr<SampleDecoder>> dec;
    for (const auto& p : plans) {
      int w = p.normalized ? p.normalizer->view().width : p.width, h = p.normalized ? p.normalizer->view().height : p.height;
      enc.push_back(std::make_unique<SampleEncoder>(w, h, p.codec));
      dec.push_back(std::make_unique<SampleDecoder>(w, h, p.codec.kind));
    }
    int count = 0;
    for (const auto& f : it.track.frames) {
      if (!f.found || f.frame < 0 || f.frame >= reader->frameCount()) continue;
      cv::Mat img = reader->frame(f.frame);
      if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      ExtractedFrame ef;
      ef.frame = f.frame, ef.time = f.time, ef.confidence = f.confidence;
      ef.pose[0] = f.pose.rotationDeg.x, ef.pose[1] = f.pose.rotationDeg.y, ef.pose[2] = f.pose.rotationDeg.z;
      ef.pose[3] = f.pose.translationMm.x, ef.pose[4] = f.pose.translationMm.y, ef.pose[5] = f.pose.translationMm.z;
      mouthFeatures(it.track, f, head, camera, ef);
      ef.eyeMm = NAN;  // measured in the normalized eye samples below
      e.frames.push_back(ef);
      const bool key = count == 0;  // a key sample starts every sentence; the encoder adds one every keyInterval
      for (size_t k = 0; k < plans.size(); ++k) {
        const PartPlan& p = plans[k];
        ExtractedSample s;
        cv::Mat sample;
        if (p.normalized) {
          sample = p.normalizer->normalize(img, f.pose, camera);
          s.pcaInput = pcaInput(sample, p.alpha, p.gridW, p.gridH);
          if (p.globeCentre) {
            const double open = eyeOpeningMm(sample, p.normalizer->view(), *p.globeCentre);
            if (std::isfinite(open)) e.frames.back().eyeMm = std::isfinite(e.frames.back().eyeMm) ? 0.5 * (e.frames.back().eyeMm + open) : open;
          }
        } else {
          glm::dvec2 c = camera.project(f.pose.toCamera(baseCentre));
          s.cropX = std::clamp(static_cast<int>(std::lround(c.x - p.width / 2.0)), 0, img.cols - p.width);
          s.cropY = std::clamp(static_cast<int>(std::lround(c.y - p.height / 2.0)), 0, img.rows - p.height);
          sample = img(cv::Rect(s.cropX, s.cropY, p.width, p.height)).clone();
        }
        EncodedSample es = enc[k]->encode(sample, key);
        s.key = es.key;
        s.bytes = std::move(es.bytes);
        cv::Mat back = dec[k]->decodeNext(s.bytes);
        s.psnr = static_cast<float>(psnr(sample, back));
        e.parts[k].push_back(std::move(s));
      }
      ++count;
    }
    if (e.frames.empty()) throw DataError("no frame with a found face");
    return e;
  };
  const int jobs = options.jobs > 0 ? options.jobs : std::max(1u, std::thread::hardware_concurrency());
  auto worker = [&] {
    for (;;) {
      if (progress.cancelRequested()) return;
      size_t i = next.fetch_add(1);
      if (i >= items.size()) return;
      const std::string& id = items[i].sentence->id;
      const fs::path file = work / (id + ".bin");
      try {
        if (!options.redo && fs::exists(file)) {
          ++resumed;
        } else {
          saveExtracted(extract(items[i]), file);
          ++built;
        }
        ok[i] = 1;
      } catch (const std::exception& e) {
        fail(id, e.what());
      }
      int done = ++finished;
      std::lock_guard<std::mutex> lock(progressMutex);
      progress.report(0.02 + 0.83 * done / items.size(), "extracting samples");
    }
  };
  {
    std::vector<std::thread> threads;
    for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
  }
  report.built = built, report.resumed = resumed;
  if (progress.cancelRequested()) {
    report.cancelled = true;
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return report;
  }

  // 4. Load every extraction, fit PCA per normalized part.
  progress.report(0.86, "PCA");
  std::vector<std::pair<const Item*, Extracted>> all;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!ok[i]) continue;
    try {
      all.push_back({&items[i], loadExtracted(work / (items[i].sentence->id + ".bin"))});
    } catch (const Error& e) {
      fail(items[i].sentence->id, e.what());
    }
  }
  if (all.empty()) throw DataError("no sentence could be extracted: " + (report.failures.empty() ? std::string() : report.failures.front().message));
  std::vector<PcaBasis> bases(plans.size());
  for (size_t k = 0; k < plans.size(); ++k) {
    if (!plans[k].normalized) continue;
    std::vector<std::vector<float>> data;
    for (const auto& [it, e] : all)
      for (const auto& s : e.parts[k]) data.push_back(s.pcaInput);
    if (data.size() >= 2) bases[k] = PcaBasis::fit(data, plans[k].gridW, plans[k].gridH, options.keepVariance, options.maxComponents);
  }

  // 5. Archives and catalog. The manifest is written last: until then the folder is no model.
  progress.report(0.9, "writing the catalog");
  fs::remove(outDir / ModelDatabase::kManifestName);
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(outDir / (std::string(ModelDatabase::kCatalogName) + suffix));
  sql::Database db(outDir / ModelDatabase::kCatalogName, true);
  sql::Transaction tx(db);
  db.exec(catalog::kSchema);
  auto meta = db.prepare("INSERT INTO meta(key, value) VALUES (?, ?)");
  meta.bind(1, "version").bind(2, std::to_string(ModelDatabase::kVersion)).run();
  meta.bind(1, "viseme_level").bind(2, std::to_string(options.visemeLevel)).run();
  meta.bind(1, "session").bind(2, fs::absolute(session.root()).string()).run();
  meta.bind(1, "created").bind(2, utcNow()).run();
  meta.bind(1, "camera").bind(2, nlohmann::json{{"fx", camera.fx}, {"fy", camera.fy}, {"cx", camera.cx}, {"cy", camera.cy}, {"width", camera.width}, {"height", camera.height}}.dump()).run();
  auto insSentence = db.prepare("INSERT INTO sentences(id, ord, transcript, frames, fps, used) VALUES (?, ?, ?, ?, ?, ?)");
  auto insExpression = db.prepare("INSERT OR REPLACE INTO expressions(part, name, sentence, duration_s) VALUES (?, ?, ?, ?)");
  auto insSegment = db.prepare("INSERT INTO segments(sentence, idx, phoneme, begin_s, end_s) VALUES (?, ?, ?, ?, ?)");
  auto insFrame = db.prepare(
      "INSERT INTO frames(sentence, frame, time_s, rx, ry, rz, tx, ty, tz, mouth_width_mm, upper_lip_mm, lower_lip_mm, eye_height_mm, "
      "confidence, discarded, reason, opening_mm) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  auto insAcoustics = db.prepare("INSERT INTO acoustics(frame_id, cepstra) VALUES (?, ?)");
  auto insSample = db.prepare(
      "INSERT INTO samples(part, frame_id, ordinal, key_ordinal, offset, size, psnr, crop_x, crop_y, pca) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  std::vector<std::ofstream> archives(plans.size());
  std::vector<int64_t> offsets(plans.size()), ordinals(plans.size(), 0), keys(plans.size(), 0);
  std::vector<double> psnrSum(plans.size(), 0), psnrMin(plans.size(), 99);
  for (size_t k = 0; k < plans.size(); ++k) {
    archives[k].open(outDir / "parts" / (plans[k].name + ".samples"), std::ios::binary | std::ios::trunc);
    const PartPlan& p = plans[k];
    char header[32] = "THEADSMP";
    uint32_t fields[4] = {1, static_cast<uint32_t>(p.normalized ? p.normalizer->view().width : p.width),
                          static_cast<uint32_t>(p.normalized ? p.normalizer->view().height : p.height), p.codec.chroma444 ? 1u : 0u};
    std::memcpy(header + 8, fields, sizeof fields);
    archives[k].write(header, sizeof header);
    offsets[k] = sizeof header;
  }
  int order = 0;
  for (const auto& s : session.sentences()) {
    auto found = std::find_if(all.begin(), all.end(), [&](const auto& a) { return a.first->sentence == &s; });
    insSentence.bind(1, s.id).bind(2, order++).bind(3, s.transcript).bind(4, s.frames);
    insSentence.bind(5, frameRateOf(s.frameRate)).bind(6, found == all.end() ? 0 : static_cast<int64_t>(found->second.frames.size())).run();
  }
  for (auto& [it, e] : all) {
    const std::string& id = it->sentence->id;
    for (size_t i = 0; i < e.segments.size(); ++i)
      insSegment.bind(1, id).bind(2, static_cast<int64_t>(i)).bind(3, phonemeName(e.segments[i].phoneme))
          .bind(4, e.segments[i].range.begin.count()).bind(5, e.segments[i].range.end.count()).run();
    const std::vector<char> outliers = poseOutliers(e.frames, options.poseOutlierDeg);
    // A sentence recorded as an expression (§3.4.6): an expression segment, its frames kept out
    // of the speech tables (discarded with the reason), played by the player at Expr markers.
    const std::optional<ExpressionMarker> expression = expressionSentence(it->sentence->transcript);
    if (expression) {
      insExpression.bind(1, expression->part).bind(2, expression->name).bind(3, id).bind(4, expression->duration.count()).run();
      ++report.expressions;
    }
    const std::string expressionReason = expression ? "expression " + expression->name + " (" + expression->part + ")" : "";
    std::vector<FrameAcoustics::Vector> sound;
    try {
      std::vector<double> times;
      for (const auto& f : e.frames) times.push_back(f.time);
      sound = sentenceAcoustics(session, *it->sentence, times);
    } catch (const Error&) {
      ++report.withoutAcoustics;  // the samples are still good; only the acoustic target misses them
    }
    for (size_t i = 0; i < e.frames.size(); ++i) {
      const ExtractedFrame& f = e.frames[i];
      insFrame.bind(1, id).bind(2, f.frame).bind(3, f.time);
      for (int c = 0; c < 6; ++c) insFrame.bind(4 + c, f.pose[c]);
      auto val = [&](int col, double v) {
        if (std::isfinite(v)) insFrame.bind(col, v);
        else insFrame.bindNull(col);
      };
      val(10, f.widthMm), val(11, f.upperMm), val(12, f.lowerMm), val(13, f.eyeMm), val(17, f.openingMm);
      insFrame.bind(14, f.confidence).bind(15, outliers[i] || expression ? 1 : 0);
      insFrame.bind(16, expression ? expressionReason : outliers[i] ? "pose outlier (found by build-db)" : "").run();
      report.poseOutliers += outliers[i];
      const int64_t frameId = db.lastInsertId();
      if (i < sound.size()) insAcoustics.bind(1, frameId).bindBlob(2, sound[i].data(), sizeof(FrameAcoustics::Vector)).run();
      for (size_t k = 0; k < plans.size(); ++k) {
        const ExtractedSample& s = e.parts[k][i];
        if (s.key || i == 0) keys[k] = ordinals[k];
        archives[k].write(reinterpret_cast<const char*>(s.bytes.data()), static_cast<std::streamsize>(s.bytes.size()));
        insSample.bind(1, plans[k].name).bind(2, frameId).bind(3, ordinals[k]).bind(4, keys[k]).bind(5, offsets[k]);
        insSample.bind(6, static_cast<int64_t>(s.bytes.size())).bind(7, static_cast<double>(s.psnr)).bind(8, s.cropX).bind(9, s.cropY);
        if (bases[k].size()) {
          std::vector<float> c = bases[k].project(s.pcaInput);
          insSample.bindBlob(10, c.data(), c.size() * sizeof(float));
        } else {
          insSample.bindNull(10);
        }
        insSample.run();
        offsets[k] += static_cast<int64_t>(s.bytes.size());
        ++ordinals[k];
        psnrSum[k] += s.psnr;
        psnrMin[k] = std::min<double>(psnrMin[k], s.psnr);
      }
    }
    catalog::relabelSentence(db, id);
    report.frames += static_cast<int64_t>(e.frames.size());
  }
  auto insPart = db.prepare(
      "INSERT INTO parts(name, normalized, width, height, px_per_mm, origin_x, origin_y, offset_x, offset_y, chroma444, archive, samples, "
      "bytes, pca_components, pca_variance, mean_psnr, min_psnr, codec) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  auto insPca = db.prepare("INSERT INTO pca(part, grid_w, grid_h, mean, components, eigenvalues, total_variance) VALUES (?, ?, ?, ?, ?, ?, ?)");
  nlohmann::ordered_json partsJson = nlohmann::ordered_json::array();
  for (size_t k = 0; k < plans.size(); ++k) {
    archives[k].close();
    if (!archives[k]) throw IoError("cannot write the sample archive", ErrorContext::inFile(outDir / "parts" / (plans[k].name + ".samples")));
    const PartPlan& p = plans[k];
    PartView v = p.normalized ? p.normalizer->view() : PartView{p.name, p.width, p.height, 1.0, {}, {}};
    const int64_t bytes = offsets[k] - 32;
    insPart.bind(1, p.name).bind(2, p.normalized ? 1 : 0).bind(3, v.width).bind(4, v.height).bind(5, v.pxPerMm);
    insPart.bind(6, v.originMm.x).bind(7, v.originMm.y).bind(8, v.offsetMm.x).bind(9, v.offsetMm.y).bind(10, p.codec.chroma444 ? 1 : 0);
    insPart.bind(11, "parts/" + p.name + ".samples").bind(12, ordinals[k]).bind(13, bytes).bind(14, bases[k].size());
    insPart.bind(15, bases[k].explained(bases[k].size())).bind(16, ordinals[k] ? psnrSum[k] / ordinals[k] : 0.0).bind(17, psnrMin[k]);
    insPart.bind(18, sampleCodecName(p.codec.kind)).run();
    if (bases[k].size()) {
      std::vector<float> comps;
      for (const auto& c : bases[k].components) comps.insert(comps.end(), c.begin(), c.end());
      std::vector<float> ev(bases[k].eigenvalues.begin(), bases[k].eigenvalues.end());
      insPca.bind(1, p.name).bind(2, p.gridW).bind(3, p.gridH).bindBlob(4, bases[k].mean.data(), bases[k].mean.size() * sizeof(float));
      insPca.bindBlob(5, comps.data(), comps.size() * sizeof(float)).bindBlob(6, ev.data(), ev.size() * sizeof(float));
      insPca.bind(7, bases[k].totalVariance).run();
      cv::imwrite((outDir / ("eigen-" + p.name + ".png")).string(), eigenImageSheet(bases[k], 12, std::max(2, 120 / p.gridW)));
    }
    if (p.normalized) {
      cv::imwrite((outDir / "masks" / (p.name + ".png")).string(), alphaMask8(p.alpha));
      if (const PartContours* pc = contours.find(p.name)) {
        auto poly = [](const std::vector<glm::dvec2>& v) {
          nlohmann::json a = nlohmann::json::array();
          for (const auto& q : v) a.push_back({q.x, q.y});
          return a.dump();
        };
        auto im = db.prepare("INSERT INTO masks(part, inner_contour, outer_contour, png) VALUES (?, ?, ?, ?)");
        im.bind(1, p.name).bind(2, poly(pc->inner)).bind(3, poly(pc->outer)).bind(4, "masks/" + p.name + ".png").run();
      }
    }
    report.samples += ordinals[k];
    partsJson.push_back({{"name", p.name}, {"kind", p.normalized ? "normalized" : "recorded base face"}, {"width", v.width},
                         {"height", v.height}, {"px_per_mm", v.pxPerMm}, {"samples", ordinals[k]}, {"bytes", bytes},
                         {"archive", "parts/" + p.name + ".samples"}, {"codec", sampleCodecName(p.codec.kind)},
                         {"crf", p.codec.crf}, {"key_interval", p.codec.keyIntervalFor(v.width, v.height)}, {"chroma", p.codec.chroma444 ? "4:4:4" : "4:2:0"},
                         {"pca_components", bases[k].size()}});
  }
  progress.report(0.95, "feature weights and viseme distances");
  catalog::recomputeDerived(db);
  tx.commit();
  writeMaskContours(contours, outDir / "masks" / MaskContours::kFileName);
  nlohmann::ordered_json manifest;
  manifest["format"] = "thead-model";
  manifest["version"] = ModelDatabase::kVersion;
  manifest["created"] = utcNow();
  manifest["session"] = session.name();
  manifest["sentences"] = static_cast<int>(all.size());
  manifest["frames"] = report.frames;
  manifest["catalog"] = ModelDatabase::kCatalogName;
  manifest["viseme_level"] = options.visemeLevel;
  manifest["parts"] = partsJson;
  writeTextFile(outDir / ModelDatabase::kManifestName, manifest.dump(2) + "\n");
  std::error_code ec;
  fs::remove_all(work, ec);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.report(1.0, "done");
  return report;
}

AcousticsReport addModelAcoustics(const Session& session, const std::filesystem::path& modelDir, ProgressSink& progress) {
  ModelDatabase model = ModelDatabase::open(modelDir);
  AcousticsReport report;
  std::map<std::string, std::vector<ModelFrame>> bySentence;
  for (auto& f : model.frames()) bySentence[f.sentence].push_back(std::move(f));
  std::map<int64_t, std::vector<float>> all;
  int done = 0;
  for (const auto& [id, frames] : bySentence) {
    if (progress.cancelRequested()) {
      report.cancelled = true;
      return report;  // nothing written
    }
    progress.report(static_cast<double>(done++) / bySentence.size(), id);
    const Sentence* s = session.find(id);
    try {
      if (!s) throw DataError("the session " + session.root().string() + " has no sentence " + id);
      std::vector<double> times;
      for (const auto& f : frames) times.push_back(f.time);
      const std::vector<FrameAcoustics::Vector> sound = sentenceAcoustics(session, *s, times);
      for (size_t i = 0; i < frames.size(); ++i) all[frames[i].id].assign(sound[i].begin(), sound[i].end());
      ++report.sentences;
      report.frames += static_cast<int64_t>(frames.size());
    } catch (const Error& e) {
      report.failures.push_back({id, e.what()});
    }
  }
  model.setAcoustics(all);
  progress.report(1.0, "done");
  return report;
}

}  // namespace thead::core
