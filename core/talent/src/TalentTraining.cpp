#include "thead/talent/TalentTraining.h"

#include <map>

#include <glm/geometric.hpp>

#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"

namespace thead::core {

AnalysisTraining trainingFromTruth(const Session& session, int frames) {
  AnalysisTraining t;
  const auto& ss = session.sentences();
  if (ss.empty()) throw DataError("the session has no sentences", ErrorContext::inFile(session.manifestPath()));
  for (int k = 0; k < frames; ++k) {
    const Sentence& s = ss[static_cast<size_t>(k) % ss.size()];
    const auto csv = session.truthCsv(s.id);
    if (!std::filesystem::exists(csv))
      throw DataError("no ground truth for " + s.id + " (not a virtual-talent session?)", ErrorContext::inFile(csv));
    FaceTrack track = readFaceTrackCsv(csv);
    if (track.frames.empty()) continue;
    const FaceFrame& f = track.frames[(static_cast<size_t>(k) * 7919 + track.frames.size() / 3) % track.frames.size()];
    std::map<std::string, glm::dvec2> p;
    for (size_t i = 0; i < track.pointNames.size(); ++i) p[track.pointNames[i]] = f.points[i];
    AnalysisTraining::MarkedFrame m;
    m.sentence = s.id;
    m.frame = f.frame;
    for (const auto& n : analysisPointNames())
      if (p.count(n)) m.points.push_back({n, p[n]});
    t.frames.push_back(m);
    // Colour samples: 3x3 patches where the truth puts skin, lips and hair.
    auto reader = VideoReader::open(session.resolve(s.video));
    cv::Mat img = reader->frame(f.frame);
    auto patch = [&](glm::dvec2 c, std::vector<cv::Vec3b>& out) {
      int x = static_cast<int>(std::lround(c.x)), y = static_cast<int>(std::lround(c.y));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < img.cols && y + dy < img.rows)
            out.push_back(img.at<cv::Vec3b>(y + dy, x + dx));
    };
    const double d = glm::length(p["eye-left-inner"] - p["eye-right-inner"]);
    const glm::dvec2 down(0, 1);
    for (double a : {0.3, 0.5, 0.7}) {
      patch(p["nostril-left"] + a * (p["eye-left-outer"] - p["nostril-left"]) + glm::dvec2(0.15 * d, 0),
            t.skin);  // cheeks
      patch(p["nostril-right"] + a * (p["eye-right-outer"] - p["nostril-right"]) - glm::dvec2(0.15 * d, 0), t.skin);
      patch(p["upper-lip-outer"] + a * (p["upper-lip"] - p["upper-lip-outer"]), t.lips);
      patch(p["lower-lip-outer"] + a * (p["lower-lip"] - p["lower-lip-outer"]), t.lips);
      patch(0.5 * (p["brow-left-inner"] + p["brow-right-inner"]) - (0.3 + 0.5 * a) * d * down, t.skin);  // forehead
      patch(p["lower-lip-outer"] + (0.4 + 0.4 * a) * d * down, t.skin);                                  // chin
      patch(0.5 * (p["brow-left-inner"] + p["brow-right-inner"]) - (1.65 + 0.15 * a) * d * down, t.hair);
    }
    for (double a : {0.5, 0.75}) {  // along the lips towards the corners (not at them: mixed pixels)
      glm::dvec2 mid = 0.5 * (p["upper-lip-outer"] + p["upper-lip"]),
                 low = 0.5 * (p["lower-lip-outer"] + p["lower-lip"]);
      patch(mid + a * 0.5 * (p["mouth-left"] - mid), t.lips);
      patch(mid + a * 0.5 * (p["mouth-right"] - mid), t.lips);
      patch(low + a * 0.5 * (p["mouth-left"] - low), t.lips);
      patch(low + a * 0.5 * (p["mouth-right"] - low), t.lips);
    }
  }
  return t;
}

int truthAsAnalysis(const Session& session) {
  namespace fs = std::filesystem;
  fs::create_directories(session.analysisDir());
  int copied = 0;
  for (const auto& sen : session.sentences()) {
    const fs::path truth = session.truthCsv(sen.id);
    if (!fs::exists(truth)) continue;
    std::error_code ec;
    fs::copy_file(truth, session.analysisCsv(sen.id), fs::copy_options::overwrite_existing, ec);
    if (ec) throw IoError("cannot copy the ground truth: " + ec.message(), ErrorContext::inFile(truth));
    ++copied;
  }
  if (!copied)
    throw DataError("the session has no ground truth (truth/ID.csv): not a virtual-talent session",
                    ErrorContext::inFile(session.root()));
  return copied;
}

}  // namespace thead::core
