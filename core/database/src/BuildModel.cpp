#include "thead/database/BuildModel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>

#include "BuildStages.h"
#include "thead/base/Error.h"
#include "thead/base/Parallel.h"
#include "thead/database/ModelDatabase.h"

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
  std::snprintf(b, sizeof b,
                "build-db: %d of %d sentences (%d extracted, %d resumed, %d failed), %lld frames (%lld pose outliers "
                "discarded), %lld samples in %.1f s%s",
                built + resumed, sentences, built, resumed, failed, static_cast<long long>(frames),
                static_cast<long long>(poseOutliers), static_cast<long long>(samples), seconds,
                cancelled ? " (cancelled)" : "");
  std::string out = b;
  if (expressions) out += "; " + std::to_string(expressions) + " expression segment" + (expressions > 1 ? "s" : "");
  if (withoutAcoustics)
    out += "; " + std::to_string(withoutAcoustics) + " without acoustics (their sound could not be decoded)";
  return out;
}

namespace {

using build::Extracted;
using build::Item;
using build::PartPlan;
using Extractions = std::vector<std::pair<const Item*, Extracted>>;

struct ExtractionCounts {
  int built = 0, resumed = 0;
  std::vector<char> ok;  ///< per item: extracted now or before
};

/// Extraction by parallel jobs, each sentence into MODEL/.build/ID.bin (written atomically),
/// so that an interrupted build resumes where it stopped. This is the batch runner's pool
/// (parallelFor) but not runBatch itself: runBatch records each outcome in the session's
/// manifest, and a build only reads its session (which may be read-only, another studio's);
/// its resume state is the model folder's .build/.
ExtractionCounts extractSentences(const BuildModelInputs& in, const std::vector<Item>& items,
                                  const std::vector<PartPlan>& plans, glm::dvec3 baseCentre,
                                  const BuildModelOptions& options, ProgressSink& progress, build::FailureLog& fail) {
  const fs::path work = in.model / ".build";
  fs::create_directories(work);
  fs::create_directories(in.model / "parts");
  fs::create_directories(in.model / "masks");
  std::atomic<int> finished{0}, built{0}, resumed{0};
  ExtractionCounts counts;
  counts.ok.assign(items.size(), 0);
  std::mutex progressMutex;
  auto one = [&](size_t i) {
    const std::string& id = items[i].sentence->id;
    const fs::path file = work / (id + ".bin");
    try {
      if (!options.redo && fs::exists(file)) {
        ++resumed;
      } else {
        build::saveExtracted(build::extractSentence(in, items[i], plans, baseCentre), file);
        ++built;
      }
      counts.ok[i] = 1;
    } catch (const std::exception& e) {
      fail(id, e.what());
    }
    const int done = ++finished;
    std::lock_guard<std::mutex> lock(progressMutex);
    progress.report(0.02 + 0.83 * done / items.size(), "extracting samples");
  };
  parallelFor(items.size(), options.jobs, one, [&] { return progress.cancelRequested(); });
  counts.built = built, counts.resumed = resumed;
  return counts;
}

/// Every extraction of the sentences extracted (a file that can't be read is a failure).
Extractions loadExtractions(const BuildModelInputs& in, const std::vector<Item>& items, const std::vector<char>& ok,
                            build::FailureLog& fail) {
  Extractions all;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!ok[i]) continue;
    try {
      all.push_back({&items[i], build::loadExtracted(in.model / ".build" / (items[i].sentence->id + ".bin"))});
    } catch (const Error& e) {
      fail(items[i].sentence->id, e.what());
    }
  }
  return all;
}

std::string firstFailure(const BuildModelReport& report) {
  return report.failures.empty() ? std::string() : report.failures.front().message;
}

}  // namespace

BuildModelReport buildModel(const BuildModelInputs& in, const BuildModelOptions& options, ProgressSink& progress,
                            const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  if (!options.isValid(&why)) throw DataError("build-db options: " + why);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  BuildModelReport report;
  build::FailureLog fail(report, onFailure);

  // 1. The sentences with an analysis and phoneme labels.
  const std::vector<Item> items = build::readSentences(in.session, options, report, fail);
  if (items.empty()) {
    const std::string first = firstFailure(report);
    throw DataError("no sentence of the session can go into a model" + (first.empty() ? first : ": " + first));
  }
  progress.report(0.01, "planning");

  // 2. Resolution and placement of each part, from the analysed poses.
  std::vector<PartPlan> plans = build::planNormalizedParts(in, items, options);
  if (options.baseFace) {
    const cv::Size image = build::frameSize(in, items);
    if (auto base = build::planBaseFace(in, items, options, image)) plans.push_back(std::move(*base));
    build::writeBackdrop(in, items, image);
  }
  const glm::dvec3 baseCentre = options.baseFace ? build::partCentre(in.head, parts::kBase) : glm::dvec3(0.0);

  // 3. Extraction of every sentence (parallel, resumable).
  const ExtractionCounts counts = extractSentences(in, items, plans, baseCentre, options, progress, fail);
  report.built = counts.built, report.resumed = counts.resumed;
  if (progress.cancelRequested()) {
    report.cancelled = true;
    report.seconds = elapsed();
    return report;
  }

  // 4. Every extraction loaded, PCA per normalized part.
  progress.report(0.86, "PCA");
  const Extractions all = loadExtractions(in, items, counts.ok, fail);
  if (all.empty()) throw DataError("no sentence could be extracted: " + firstFailure(report));
  const std::vector<PcaBasis> bases = build::fitPca(plans, all, options);

  // 5. Archives, catalog and masks; the manifest last (until then the folder is no model).
  progress.report(0.9, "writing the catalog");
  const nlohmann::ordered_json partsJson = build::writeCatalog(in, plans, bases, all, options, report, progress);
  build::writeManifest(in, partsJson, all.size(), options, report);
  std::error_code ec;
  fs::remove_all(in.model / ".build", ec);
  report.seconds = elapsed();
  progress.report(1.0, "done");
  return report;
}

AcousticsReport addModelAcoustics(const Session& session, const std::filesystem::path& modelDir,
                                  ProgressSink& progress) {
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
      const std::vector<FrameAcoustics::Vector> sound = build::sentenceAcoustics(session, *s, times);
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
