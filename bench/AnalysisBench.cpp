// Image analysis speed (issue 6 goal: >= 100 frames a second on one core at 360x288, pose
// included): one frame analysed with tracking from the last (analyzeFrame, as analyzeVideo runs
// it, decoding excluded), on GRID s1's sentence bbaf2n when ../shared/data is present, and on
// the virtual talent recorded at 360x288.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/media/VideoReader.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Import.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  FaceModel model;
  CameraIntrinsics camera;
  std::vector<cv::Mat> frames;
};

void run(benchmark::State& state, const Fixture& f) {
  FaceFrame prev;
  size_t k = 0;
  int64_t found = 0, analysed = 0;
  for (auto _ : state) {
    const cv::Mat& img = f.frames[k];
    const cv::Mat* last = k ? &f.frames[k - 1] : nullptr;
    FaceFrame r = analyzeFrame(img, f.model, f.camera, prev.found ? &prev : nullptr, last);
    found += r.found, ++analysed;
    prev = r.found ? r : FaceFrame{};
    if (++k == f.frames.size()) k = 0, prev = FaceFrame{};
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["found"] = analysed ? static_cast<double>(found) / analysed : 0;
}

void readFrames(const Session& s, Fixture& f) {
  auto reader = VideoReader::open(s.resolve(s.sentences().front().video));
  for (int64_t k = 0; k < reader->frameCount(); ++k) f.frames.push_back(reader->frame(k).clone());
}

}  // namespace

static void BM_AnalyzeFrameGrid(benchmark::State& state) {
  static fs::path dir = fs::temp_directory_path() / "thead-analysis-bench-grid";
  const fs::path grid = fs::path(THEAD_SHARED_DATA_DIR) / "grid/s1";
  if (!fs::exists(grid)) {
    state.SkipWithError("../shared/data/grid/s1 is absent");
    return;
  }
  static Fixture f = [&] {
    Fixture x;
    fs::remove_all(dir);
    ImportOptions io;
    io.layout = ImportLayout::Grid;
    io.batch.only = {"bbaf2n"};
    NullProgress np;
    importRecordings(grid, dir, io, np);
    Session s = Session::open(dir);
    x.camera = CameraIntrinsics::talentDefault(360, 288);
    x.model = trainSessionFaceModel(
                  {s, AnalysisTraining::read(fs::path(THEAD_SOURCE_DIR) / "resources/talents/grid-s1-training.json"),
                   buildGenericHead().landmarkPositions(poseFeatures()), x.camera},
                  RecordedKernelOptions{}, np)
                  .model;
    readFrames(s, x);
    return x;
  }();
  run(state, f);
}
BENCHMARK(BM_AnalyzeFrameGrid)->Unit(benchmark::kMillisecond);

static void BM_AnalyzeFrameTalent(benchmark::State& state) {
  static Fixture f = [] {
    Fixture x;
    const fs::path dir = fs::temp_directory_path() / "thead-analysis-bench-talent";
    fs::remove_all(dir);
    TalentRecordOptions o;
    o.width = 360, o.height = 288;
    NullProgress np;
    HeadModel head = buildGenericHead();
    recordTalentSession(dir, {"Bin blue at f two now."}, head, o, np);
    Session s = Session::open(dir);
    x.camera = CameraIntrinsics::talentDefault(o.width, o.height);
    x.model = trainSessionFaceModel({s, trainingFromTruth(s, 4), head.landmarkPositions(poseFeatures()), x.camera},
                                    RecordedKernelOptions{}, np)
                  .model;
    readFrames(s, x);
    return x;
  }();
  run(state, f);
}
BENCHMARK(BM_AnalyzeFrameTalent)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
