#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include "BuildStages.h"
#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"

namespace thead::core::build {

namespace fs = std::filesystem;

namespace {

// The per-sentence extraction file (MODEL/.build/ID.bin).
constexpr uint32_t kBuildMagic = 0x54484232;  // "THB2"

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
    const auto n = get<uint64_t>();
    if (n > (b_.size() - pos_) / sizeof(T)) truncated();  // more than the file holds (n * sizeof(T) could wrap)
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), b_.data() + pos_, n * sizeof(T));  // (an empty vector's data() may be null)
    pos_ += n * sizeof(T);
    return v;
  }

 private:
  void need(size_t n) {
    if (n > b_.size() - pos_) truncated();
  }
  [[noreturn]] void truncated() const { throw DataError("truncated extraction file", ErrorContext::inFile(path_)); }
  const std::vector<char>& b_;
  fs::path path_;
  size_t pos_ = 0;
};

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
  const int band0 = static_cast<int>(std::lround(7 * view.pxPerMm)),
            band1 = static_cast<int>(std::lround(9 * view.pxPerMm));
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

}  // namespace

void saveExtracted(const Extracted& e, const fs::path& path) {
  Writer w;
  w.put(kBuildMagic);
  w.putVec(e.frames);
  w.put<uint64_t>(e.segments.size());
  for (const auto& s : e.segments)
    w.put<int32_t>(index(s.phoneme)), w.put(s.range.begin.count()), w.put(s.range.end.count());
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
    f.close();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError("cannot write the extraction file (is the disk full?)", ErrorContext::inFile(tmp));
    }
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

Extracted extractSentence(const BuildModelInputs& in, const Item& it, const std::vector<PartPlan>& plans,
                          glm::dvec3 baseCentre) {
  Extracted e;
  e.segments = it.segments;
  e.parts.resize(plans.size());
  auto reader = VideoReader::open(in.session.resolve(it.sentence->video));
  std::vector<std::unique_ptr<SampleEncoder>> enc;
  std::vector<std::unique_ptr<SampleDecoder>> dec;
  for (const auto& p : plans) {
    int w = p.normalized ? p.normalizer->view().width : p.width,
        h = p.normalized ? p.normalizer->view().height : p.height;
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
    mouthFeatures(it.track, f, in.head, in.camera, ef);
    ef.eyeMm = NAN;  // measured in the normalized eye samples below
    e.frames.push_back(ef);
    const bool key = count == 0;  // a key sample starts every sentence; the encoder adds one every keyInterval
    for (size_t k = 0; k < plans.size(); ++k) {
      const PartPlan& p = plans[k];
      if (!p.normalized && !it.baseCrops) continue;  // a sentence beyond the base-face minutes
      ExtractedSample s;
      cv::Mat sample;
      if (p.normalized) {
        sample = p.normalizer->normalize(img, f.pose, in.camera, p.resampling);
        s.pcaInput = pcaInput(sample, p.alpha, p.gridW, p.gridH);
        if (p.globeCentre) {
          const double open = eyeOpeningMm(sample, p.normalizer->view(), *p.globeCentre);
          if (std::isfinite(open))
            e.frames.back().eyeMm = std::isfinite(e.frames.back().eyeMm) ? 0.5 * (e.frames.back().eyeMm + open) : open;
        }
      } else {
        glm::dvec2 c = in.camera.project(f.pose.toCamera(baseCentre));
        s.cropX = std::clamp(static_cast<int>(std::lround(c.x - p.width / 2.0)), 0, img.cols - p.width);
        s.cropY = std::clamp(static_cast<int>(std::lround(c.y - p.cropAbove)), 0, img.rows - p.height);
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
}

}  // namespace thead::core::build
