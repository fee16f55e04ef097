#pragma once
// The stages of buildModel (internal to core/database): planning the parts from the analysed
// poses (BuildPlan.cpp), extracting each sentence's samples into MODEL/.build/ID.bin
// (BuildExtract.cpp), and writing the archives, the catalog and the manifest (BuildCatalog.cpp).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "Catalog.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/database/BuildModel.h"
#include "thead/media/SampleCodec.h"
#include "thead/samples/PartNormalizer.h"
#include "thead/samples/Pca.h"
#include "thead/speech/FrameAcoustics.h"

namespace thead::core::build {

/// A sentence that goes into the model: its analysis and its phone segments (video time).
struct Item {
  const Sentence* sentence;
  FaceTrack track;
  std::vector<catalog::Segment> segments;
  bool baseCrops = true;  // its base-face crops are stored (chooseBaseSentences)
};

/// How one part is sampled: a normalized part (mouth, eyes) or the recorded base-face crop.
struct PartPlan {
  std::string name;
  bool normalized = true;
  std::unique_ptr<PartNormalizer> normalizer;
  Resampling resampling = Resampling::Cubic;  // of the normalized samples
  cv::Mat alpha;
  int gridW = 0, gridH = 0;
  int width = 0, height = 0;  // base crops
  int cropAbove = 0;          // base crops: rows above the projected base centre
  SampleCodecOptions codec;
  std::optional<glm::dvec2> globeCentre;  // eye parts: where the lid opening is measured (head-frame x, y)
};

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

/// Failures of any stage, reported as they happen (serialized: extraction runs in parallel).
class FailureLog {
 public:
  FailureLog(BuildModelReport& report, const std::function<void(const BatchFailure&)>& onFailure)
      : report_(report), onFailure_(onFailure) {}
  void operator()(const std::string& id, const std::string& message);

 private:
  std::mutex mutex_;
  BuildModelReport& report_;
  const std::function<void(const BatchFailure&)>& onFailure_;
};

// ---- planning (BuildPlan.cpp) ----

/// The sentences of the session (options.only) with an analysis and phoneme labels; the others
/// are failures. Counts the sentences in scope into report.sentences.
std::vector<Item> readSentences(const Session& session, const BuildModelOptions& options, BuildModelReport& report,
                                FailureLog& fail);
/// Marks the sentences whose base-face crops are stored: all when they last
/// options.baseMinutes or less (or it is 0), else sentences spread evenly over the session
/// (every k-th, by its frames) up to that many minutes.
void chooseBaseSentences(std::vector<Item>& items, const BuildModelOptions& options);
/// Head-frame x, y where the ray through an image point meets the plane z = planeZ of the head.
std::optional<glm::dvec2> backProject(const Pose& pose, const CameraIntrinsics& cam, glm::dvec2 px, double planeZ);
/// The centre of a head-model part's vertices (head frame, mm). Throws DataError without it.
glm::dvec3 partCentre(const HeadModel& head, const std::string& name);
/// Resolution and placement of each normalized part (mouth, eyes) from the analysed poses.
std::vector<PartPlan> planNormalizedParts(const BuildModelInputs& in, const std::vector<Item>& items,
                                          const BuildModelOptions& options);
/// The size of the session's frames (its first sentence's video).
cv::Size frameSize(const BuildModelInputs& in, const std::vector<Item>& items);
/// The base-face crop: the projected base part's extent at the analysed poses, kept fixed;
/// nullopt when it would be under 16 pixels a side.
std::optional<PartPlan> planBaseFace(const BuildModelInputs& in, const std::vector<Item>& items,
                                     const BuildModelOptions& options, cv::Size image);
/// The backdrop around the crops (MODEL/backdrop.png): the per-pixel median of the first frames
/// of up to nine sentences spread over the session.
void writeBackdrop(const BuildModelInputs& in, const std::vector<Item>& items, cv::Size image);

// ---- extraction (BuildExtract.cpp) ----

/// One sentence's samples of every part, encoded, with its frames' features.
Extracted extractSentence(const BuildModelInputs& in, const Item& item, const std::vector<PartPlan>& plans,
                          glm::dvec3 baseCentre);
void saveExtracted(const Extracted& e, const std::filesystem::path& path);
Extracted loadExtracted(const std::filesystem::path& path);

// ---- the catalog (BuildCatalog.cpp) ----

/// The sound of a sentence's frames (FrameAcoustics at each frame's time less the sentence's A/V
/// offset: what was heard while the frame was filmed). Throws what decoding throws.
std::vector<FrameAcoustics::Vector> sentenceAcoustics(const Session& session, const Sentence& s,
                                                      const std::vector<double>& times);
/// PCA of each normalized part over every extracted sample (empty bases for the others).
std::vector<PcaBasis> fitPca(const std::vector<PartPlan>& plans,
                             const std::vector<std::pair<const Item*, Extracted>>& all,
                             const BuildModelOptions& options);
/// The archives, the catalog (one transaction) and the mask files; returns the manifest's
/// "parts" array. Adds frames, samples, pose outliers, expressions to the report.
nlohmann::ordered_json writeCatalog(const BuildModelInputs& in, const std::vector<PartPlan>& plans,
                                    const std::vector<PcaBasis>& bases,
                                    const std::vector<std::pair<const Item*, Extracted>>& all,
                                    const BuildModelOptions& options, BuildModelReport& report, ProgressSink& progress);
/// The light of each sentence's recording (ModelDatabase::baseLight) measured on the model's
/// first base-face crop of the sentence, into the catalog's meta; nothing without base crops.
void writeBaseLight(const std::filesystem::path& model);
/// MODEL/model.json, written last: until then the folder is no model.
void writeManifest(const BuildModelInputs& in, const nlohmann::ordered_json& parts, size_t sentences,
                   const BuildModelOptions& options, const BuildModelReport& report);

}  // namespace thead::core::build
