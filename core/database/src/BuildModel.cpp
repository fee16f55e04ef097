#include "thead/database/BuildModel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>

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
  if (!(baseMargin >= 1 && baseMargin <= 4)) return bad("the base-face margin must be between 1 and 4");
  if (!(baseMinutes >= 0 && std::isfinite(baseMinutes))) return bad("the base-face minutes must be 0 (all) or more");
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
  // A sentence that cannot be extracted is left out; an extraction that cannot be written (a
  // full disk) stops the build: a model must not lose sentences to its disk.
  std::optional<IoError> writeFailure;
  std::atomic<bool> stopped{false};
  auto one = [&](size_t i) {
    const std::string& id = items[i].sentence->id;
    const fs::path file = work / (id + ".bin");
    try {
      if (!options.redo && fs::exists(file)) {
        ++resumed;
      } else {
        build::Extracted e = build::extractSentence(in, items[i], plans, baseCentre);
        try {
          build::saveExtracted(e, file);
        } catch (const IoError& w) {
          std::lock_guard<std::mutex> lock(progressMutex);
          if (!writeFailure) writeFailure = w;
          stopped = true;
          return;
        }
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
  parallelFor(items.size(), options.jobs, one, [&] { return stopped || progress.cancelRequested(); });
  if (writeFailure) throw *writeFailure;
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

/// The model folder without a trailing separator ("m/" is "m").
fs::path modelFolder(const fs::path& model) { return model.has_filename() ? model : model.parent_path(); }

/// Where a model is built before it takes its folder's place (MODEL.building), and where the old
/// one waits while they change places (MODEL.replaced).
fs::path besideModel(const fs::path& model, const char* suffix) {
  fs::path p = modelFolder(model);
  p += suffix;
  return p;
}

/// What a build writes into a model folder; the rest of an old model (closure-review.json, the
/// technician's own files) is carried over to the new one. The catalog's journal files are never
/// carried: beside another catalog they would corrupt it.
bool madeByTheBuild(const std::string& name) {
  return name == ModelDatabase::kManifestName || name.rfind(ModelDatabase::kCatalogName, 0) == 0 || name == "parts" ||
         name == "masks" || name == "head" || name == "backdrop.png" || name == "grain.json" || name == ".build" ||
         (name.rfind("eigen-", 0) == 0 && name.size() > 10 && name.substr(name.size() - 4) == ".png");
}

/// Finishes the exchange of an old model and a new one that a crash interrupted.
void recoverInterruptedInstall(const fs::path& model) {
  const fs::path replaced = besideModel(model, ".replaced"), building = besideModel(model, ".building");
  std::error_code ec;
  if (!fs::exists(replaced)) return;
  if (fs::exists(model)) {
    fs::remove_all(replaced, ec);  // the new model was in place: the old one only waited to be removed
  } else if (fs::exists(building / ModelDatabase::kManifestName)) {
    fs::rename(building, model);  // the new model was finished
    fs::remove_all(replaced, ec);
  } else {
    fs::rename(replaced, model);
  }
}

/// The finished model in `built` takes `model`'s place; what else the old folder held is
/// carried over first, the old model removed last.
void installModel(const fs::path& built, const fs::path& model) {
  const fs::path target = modelFolder(model);
  if (!fs::exists(target)) {
    fs::rename(built, target);
    return;
  }
  for (const auto& e : fs::directory_iterator(target)) {
    const std::string name = e.path().filename().string();
    if (!madeByTheBuild(name) && !fs::exists(built / name)) fs::rename(e.path(), built / name);
  }
  const fs::path replaced = besideModel(model, ".replaced");
  std::error_code ec;
  fs::remove_all(replaced, ec);
  fs::rename(target, replaced);
  try {
    fs::rename(built, target);
  } catch (...) {
    fs::rename(replaced, target);
    throw;
  }
  fs::remove_all(replaced, ec);
}

/// Readies the folder a model is built in (MODEL.building, made if new) and returns it: a
/// crash's half-done exchange finished first, an old build's resume state (MODEL/.build) taken
/// over. Throws DataError where MODEL is a file.
fs::path stageBuild(const fs::path& model) {
  const fs::path target = modelFolder(model);
  if (fs::exists(target) && !fs::is_directory(target))
    throw DataError("the model's place is a file, not a folder: give another -o", ErrorContext::inFile(target));
  recoverInterruptedInstall(target);
  const fs::path building = besideModel(target, ".building");
  fs::create_directories(building);
  if (fs::is_directory(target / ".build") && !fs::exists(building / ".build"))
    fs::rename(target / ".build", building / ".build");
  return building;
}

/// What a failed build leaves, said after its error: the old model as it was, and for a failure
/// to write (a full disk) that a new run goes on where this one stopped.
std::string asItWas(const BuildModelInputs& target, const BuildModelInputs& building, bool writing) {
  const fs::path model = modelFolder(target.model);
  const std::string goesOn = "the build goes on from " + building.model.string() + " when run again";
  if (fs::exists(model / ModelDatabase::kManifestName))
    return "; the model in " + model.string() + " is as it was" + (writing ? " (" + goesOn + ")" : "");
  return writing ? "; " + goesOn : "";
}

std::string firstFailure(const BuildModelReport& report) {
  return report.failures.empty() ? std::string() : report.failures.front().message;
}

/// Stages 4-6 of buildModel: the extractions loaded and their PCA, the catalog and manifest
/// written in the building folder, what else belongs to the model, then the model installed.
void finishBuild(const BuildModelInputs& in, const BuildModelInputs& target, const std::vector<Item>& items,
                 const std::vector<PartPlan>& plans, const ExtractionCounts& counts, const BuildModelOptions& options,
                 BuildModelReport& report, ProgressSink& progress, build::FailureLog& fail) {
  // 4. Every extraction loaded, PCA per normalized part.
  progress.report(0.86, "PCA");
  const Extractions all = loadExtractions(in, items, counts.ok, fail);
  if (all.empty()) throw DataError("no sentence could be extracted: " + firstFailure(report));
  const std::vector<PcaBasis> bases = build::fitPca(plans, all, options);

  // 5. Archives, catalog and masks; the manifest last (until then the folder is no model).
  progress.report(0.9, "writing the catalog");
  const nlohmann::ordered_json partsJson = build::writeCatalog(in, plans, bases, all, options, report, progress);
  build::writeManifest(in, partsJson, all.size(), options, report);
  progress.report(0.98, "the recordings' light");
  build::writeBaseLight(in.model);
  std::error_code ec;
  fs::remove_all(in.model / ".build", ec);

  // 6. What else belongs to the model, then the model in its folder's place.
  if (in.beforeInstall) in.beforeInstall(in.model);
  installModel(in.model, target.model);
}

}  // namespace

BuildModelReport buildModel(const BuildModelInputs& target, const BuildModelOptions& options, ProgressSink& progress,
                            const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  if (!options.isValid(&why)) throw DataError("build-db options: " + why);
  // Built beside the model's folder, resumed from there; the model takes the folder's place last.
  const BuildModelInputs in{target.session,           target.camera,       target.head, target.contours,
                            stageBuild(target.model), target.beforeInstall};
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  BuildModelReport report;
  build::FailureLog fail(report, onFailure);

  // 1. The sentences with an analysis and phoneme labels.
  std::vector<Item> items = build::readSentences(in.session, options, report, fail);
  build::chooseBaseSentences(items, options);
  if (items.empty()) {
    const std::string first = firstFailure(report);
    throw DataError("no sentence of the session can go into a model" + (first.empty() ? first : ": " + first));
  }
  progress.report(0.01, "planning");

  // 2.-6. (a failure says where the model stands)
  try {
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

    finishBuild(in, target, items, plans, counts, options, report, progress, fail);
  } catch (const IoError& e) {
    throw IoError(e.message() + asItWas(target, in, true), e.context());
  } catch (const DataError& e) {
    // Nothing to go on from (no sentence extracted): no building folder left behind.
    std::error_code ec;
    if (!fs::exists(in.model / ".build") || fs::is_empty(in.model / ".build", ec)) fs::remove_all(in.model, ec);
    throw DataError(e.message() + asItWas(target, in, false), e.context());
  }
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
