// The cost of the model as it grows (issue 30): a real model (THEAD_BENCH_MODEL, e.g. GRID s1's;
// else a 12-sentence virtual-talent model built once) grown to 100K, 300K and 1M frames
// (ScaleFixture.h, built once under THEAD_SCALE_DIR, default the build folder's scale-fixture/;
// growing to 1M takes minutes and 1.5 GB of disk), and at each size (0 = the model itself):
//   BM_OpenCatalog    ModelDatabase::open and its statistics (thead db stats)
//   BM_OpenHead       TalkingHead::open: everything synthesis reads before its first sentence,
//                     its frames and search database from the open cache (OpenCache.h, kept by an
//                     untimed first open; fresh_process_ms: the same open in a new process)
//   BM_OpenHeadFromCatalog  the same read from the catalog (the cache off): the first open
//                     after an edit
//   BM_SelectUnits    unit selection for a 4-s stretch of the model's own phonemes
//   BM_FirstFrame     plan a 4-s sentence from its text and render its first frame (2.5D)
//   BM_DiscardUndo    one scrubbing edit (30 frames discarded) and its undo, each a transaction
//                     with its recomputation, by a connection that edited before (the app's
//                     technician); first_edit_undo_ms: the same as a connection's first edit
//   BM_MoveBoundaryUndo  a closure correction (a boundary moved) and its undo
//   BM_ReviewClosures thead closures: every closure of the model reviewed
// Each reports peak_rss_mb: the peak resident memory of the same work run once in a fresh process
// of this program (opening included), and the model's bytes per frame (catalog, whole). The open
// cache is kept under THEAD_SCALE_DIR/open-cache unless THEAD_CACHE_DIR says otherwise.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

#include "thead/base/Error.h"
#include "thead/database/ClosureReview.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ScaleFixture.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/Synthesize.h"
#include "thead/synthesis/UnitSelection.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {

const char* kSentence = "Please place the blue box by the window, and bring me my map of the bay.";

fs::path scaleDir() {
  if (const char* env = std::getenv("THEAD_SCALE_DIR")) return env;
  return fs::path(THEAD_BINARY_DIR) / "scale-fixture";
}

/// Whether a fixture folder holds a model this program opens (not one of an older format).
bool usable(const fs::path& model) {
  if (!fs::exists(model / "model.json")) return false;
  try {
    ModelDatabase::open(model);
    return true;
  } catch (const Error& e) {
    std::cerr << "the fixture " << model << " is made again: " << e.what() << "\n";
    return false;
  }
}

/// The model grown from: THEAD_BENCH_MODEL, else a virtual-talent model built once.
fs::path sourceModel() {
  if (const char* env = std::getenv("THEAD_BENCH_MODEL")) return env;
  const fs::path root = scaleDir() / "virtual";
  if (!usable(root / "model")) {
    fs::remove_all(root);
    NullProgress np;
    createTalentModel({root / "session", root / "model", buildGenericHead()},
                      TalentModelOptions::virtualTalentTruth(talentSentences(12, 5), {}), np);
  }
  return root / "model";
}

/// The model of n frames (0: the source itself), grown the first time.
fs::path modelOf(int64_t n) {
  if (n == 0) return sourceModel();
  const std::string tag =
      fs::path(sourceModel()).parent_path().filename().string() + "-" + fs::path(sourceModel()).filename().string();
  const fs::path dir = scaleDir() / (tag + "-" + std::to_string(n));
  if (!usable(dir)) {
    GrowModelOptions o;
    o.frames = n;
    NullProgress np;
    std::cerr << "growing " << sourceModel() << " to " << n << " frames in " << dir << "\n";
    growModel(sourceModel(), dir, o, np);
  }
  return dir;
}

HeadModel headOf(const fs::path& model) {
  return fs::exists(model / "head") ? thead::mesh::readHeadModel(model / "head") : buildGenericHead();
}

/// A 4-s stretch of the model's own phonemes.
std::vector<Phoneme> fourSeconds(const SelectionDatabase& db) {
  std::vector<Phoneme> target;
  for (size_t e = 0; e < db.size() && target.size() < static_cast<size_t>(4 * db.fps); ++e)
    target.push_back(static_cast<Phoneme>(db.phoneme[e]));
  return target;
}

/// The work each benchmark times, once (for the peak memory, in a fresh process).
const std::map<std::string, std::function<void(const fs::path&)>>& operations() {
  static const std::map<std::string, std::function<void(const fs::path&)>> ops = {
      {"open-catalog", [](const fs::path& m) { benchmark::DoNotOptimize(ModelDatabase::open(m).statistics()); }},
      {"open-head", [](const fs::path& m) { benchmark::DoNotOptimize(TalkingHead::open(m, headOf(m))); }},
      {"open-head-catalog",
       [](const fs::path& m) {
         setenv("THEAD_OPEN_CACHE", "off", 1);
         benchmark::DoNotOptimize(TalkingHead::open(m, headOf(m)));
       }},
      {"select",
       [](const fs::path& m) {
         const SelectionDatabase db = SelectionDatabase::fromModel(ModelDatabase::open(m));
         benchmark::DoNotOptimize(selectUnits(db, fourSeconds(db), SelectionOptions{}).totalCost);
       }},
      {"first-frame",
       [](const fs::path& m) {
         TalkingHead th = TalkingHead::open(m, headOf(m));
         AnimationPlan plan = planAnimation(th, SpeechInput::fromText(kSentence), SynthesisOptions{});
         benchmark::DoNotOptimize(makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD)->render(plan.frames.front()));
       }},
      {"discard-undo",
       [](const fs::path& m) {
         ModelDatabase db = ModelDatabase::open(m);
         const std::string s = db.sentences().front().id;
         db.discard(s, FrameRange{15, 45}, "bench");
         db.undo();
       }},
      {"move-undo",
       [](const fs::path& m) {
         ModelDatabase db = ModelDatabase::open(m);
         const std::string s = db.sentences().front().id;
         const auto segs = db.segments(s);
         const int b = static_cast<int>(segs.size() / 2);
         db.moveBoundary(s, b, Seconds(segs[b].second.end.count() + 0.3 * segs[b + 1].second.duration().count()));
         db.undo();
       }},
      {"closures", [](const fs::path& m) { benchmark::DoNotOptimize(reviewClosures(ModelDatabase::open(m)).size()); }},
  };
  return ops;
}

/// This process's peak resident memory (MB): VmHWM, of its own address space (ru_maxrss would
/// count the parent's pages a forked child started with).
double ownPeakMb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return -1;
}

struct FreshRun {
  double peakMb = -1, ms = -1;  ///< peak resident memory; the operation's wall time (the model's head read excluded)
};

/// One operation run in a fresh process of this program.
FreshRun freshRun(const std::string& op, const fs::path& model) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string cmd = "'" + self + "' --peak " + op + " '" + model.string() + "'";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {};
  char buf[128] = {};
  const bool read = std::fgets(buf, sizeof buf, p) != nullptr;
  FreshRun r;
  if (pclose(p) == 0 && read && std::sscanf(buf, "%lf %lf", &r.peakMb, &r.ms) == 2) return r;
  return {};
}

void sizeCounters(benchmark::State& state, const fs::path& m, const std::string& op) {
  const ModelStatistics s = ModelDatabase::open(m).statistics();
  const double catalog = static_cast<double>(fs::file_size(m / ModelDatabase::kCatalogName));
  state.counters["frames"] = static_cast<double>(s.frames);
  state.counters["catalog_B_per_frame"] = catalog / static_cast<double>(s.frames);
  state.counters["model_B_per_frame"] = static_cast<double>(s.totalBytes) / static_cast<double>(s.frames);
  const FreshRun fresh = freshRun(op, m);
  state.counters["peak_rss_mb"] = fresh.peakMb;
  if (op.rfind("open-head", 0) == 0) state.counters["fresh_process_ms"] = fresh.ms;
}

/// A copy of the model for the edits (the fixture stays as grown).
fs::path editCopy(const fs::path& m) {
  const fs::path copy = scaleDir() / "edit-copy";
  fs::remove_all(copy);
  fs::create_directories(copy);
  for (const auto& e : fs::directory_iterator(m))
    if (e.path().filename() == "parts")  // the archives are only read: linked, not copied
      fs::create_directory_symlink(fs::absolute(e.path()), copy / "parts");
    else
      fs::copy(e.path(), copy / e.path().filename(), fs::copy_options::recursive);
  return copy;
}

}  // namespace

static void BM_OpenCatalog(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(ModelDatabase::open(m).statistics());
  sizeCounters(state, m, "open-catalog");
}

static void BM_OpenHead(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  const HeadModel h = headOf(m);
  benchmark::DoNotOptimize(TalkingHead::open(m, h));  // not timed: keeps the open cache
  for (auto _ : state) benchmark::DoNotOptimize(TalkingHead::open(m, h));
  sizeCounters(state, m, "open-head");
}

static void BM_OpenHeadFromCatalog(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  const HeadModel h = headOf(m);
  setenv("THEAD_OPEN_CACHE", "off", 1);
  for (auto _ : state) benchmark::DoNotOptimize(TalkingHead::open(m, h));
  unsetenv("THEAD_OPEN_CACHE");
  sizeCounters(state, m, "open-head-catalog");
}

static void BM_SelectUnits(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  const SelectionDatabase db = SelectionDatabase::fromModel(ModelDatabase::open(m));
  const std::vector<Phoneme> target = fourSeconds(db);
  int64_t nodes = 0;
  for (auto _ : state) nodes = selectUnits(db, target, SelectionOptions{}).graphNodes;
  state.counters["graph_nodes"] = static_cast<double>(nodes);
  sizeCounters(state, m, "select");
}

static void BM_FirstFrame(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  TalkingHead th = TalkingHead::open(m, headOf(m));
  const SpeechInput in = SpeechInput::fromText(kSentence);
  for (auto _ : state) {
    AnimationPlan plan = planAnimation(th, in, SynthesisOptions{});
    benchmark::DoNotOptimize(makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD)->render(plan.frames.front()));
  }
  sizeCounters(state, m, "first-frame");
}

static void BM_DiscardUndo(benchmark::State& state) {
  const fs::path copy = editCopy(modelOf(state.range(0)));
  const std::string s = ModelDatabase::open(copy).sentences().front().id;
  {
    ModelDatabase first = ModelDatabase::open(copy);
    first.discard(s, FrameRange{15, 45}, "bench");  // not timed: a model built before the edits' statistics
    first.undo();                                   // gets them at its first edit
  }
  {
    // The first edit of a connection (thead db discard, an app's first edit): every chosen
    // centre row its recomputed medians take is read from the blocks.
    ModelDatabase fresh = ModelDatabase::open(copy);
    const auto t0 = std::chrono::steady_clock::now();
    fresh.discard(s, FrameRange{15, 45}, "bench");
    fresh.undo();
    state.counters["first_edit_undo_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  ModelDatabase db = ModelDatabase::open(copy);
  db.discard(s, FrameRange{15, 45}, "bench");  // not timed: the connection's rows read once
  db.undo();
  for (auto _ : state) {
    db.discard(s, FrameRange{15, 45}, "bench");
    db.undo();
  }
  state.SetLabel("each iteration = 2 transactions of a connection that edited before");
  sizeCounters(state, copy, "discard-undo");
}

static void BM_MoveBoundaryUndo(benchmark::State& state) {
  const fs::path copy = editCopy(modelOf(state.range(0)));
  ModelDatabase db = ModelDatabase::open(copy);
  const std::string s = db.sentences().front().id;
  const auto segs = db.segments(s);
  const int b = static_cast<int>(segs.size() / 2);  // a boundary mid-sentence, moved 30% into the next segment
  const Seconds t(segs[b].second.end.count() + 0.3 * segs[b + 1].second.duration().count());
  db.moveBoundary(s, b, t);  // not timed, as in BM_DiscardUndo
  db.undo();
  for (auto _ : state) {
    db.moveBoundary(s, b, t);
    db.undo();
  }
  state.SetLabel("each iteration = 2 transactions");
  sizeCounters(state, copy, "move-undo");
}

static void BM_ReviewClosures(benchmark::State& state) {
  const fs::path m = modelOf(state.range(0));
  const ModelDatabase db = ModelDatabase::open(m);
  size_t n = 0;
  for (auto _ : state) n = reviewClosures(db).size();
  state.counters["closures"] = static_cast<double>(n);
  sizeCounters(state, m, "closures");
}

#define THEAD_SCALE_SIZES ->Arg(0)->Arg(100000)->Arg(300000)->Arg(1000000)->Unit(benchmark::kMillisecond)
BENCHMARK(BM_OpenCatalog) THEAD_SCALE_SIZES;
BENCHMARK(BM_OpenHead) THEAD_SCALE_SIZES->Iterations(2);
BENCHMARK(BM_OpenHeadFromCatalog) THEAD_SCALE_SIZES->Iterations(2);
BENCHMARK(BM_SelectUnits) THEAD_SCALE_SIZES;
BENCHMARK(BM_FirstFrame) THEAD_SCALE_SIZES->Iterations(3);
BENCHMARK(BM_DiscardUndo) THEAD_SCALE_SIZES->Iterations(3);
BENCHMARK(BM_MoveBoundaryUndo) THEAD_SCALE_SIZES->Iterations(3);
BENCHMARK(BM_ReviewClosures) THEAD_SCALE_SIZES->Iterations(2);

int main(int argc, char** argv) {
  setenv("THEAD_CACHE_DIR", (scaleDir() / "open-cache").c_str(), 0);
  if (argc == 4 && std::strcmp(argv[1], "--peak") == 0) {  // one operation, for freshRun
    const auto& ops = operations();
    auto it = ops.find(argv[2]);
    if (it == ops.end()) return 2;
    try {
      const fs::path m = argv[3];
      if (std::string(argv[2]).rfind("open-head", 0) == 0) {  // the open alone, timed
        const HeadModel h = headOf(m);
        if (std::string(argv[2]) == "open-head-catalog") setenv("THEAD_OPEN_CACHE", "off", 1);
        const auto t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(TalkingHead::open(m, h));
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        std::cout << ownPeakMb() << " " << ms << "\n";
        return 0;
      }
      it->second(m);
      std::cout << ownPeakMb() << " -1\n";
    } catch (const std::exception& e) {
      std::cerr << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
