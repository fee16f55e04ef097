// Scan reading and fitting (issue 28's goals: a million points load in seconds; the fit of a
// 100K-point scan under 5 s on one core). Run: build/bin/mesh_bench
#include <filesystem>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanFit.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/ScanLandmarks.h"
#include "thead/mesh/SyntheticScan.h"

using namespace thead::mesh;

namespace {

const thead::core::HeadModel& generic() {
  static const thead::core::HeadModel m = readHeadModel(genericHeadModelDir());
  return m;
}

const SyntheticScan& scanOf(size_t points, bool mesh) {
  static std::map<std::pair<size_t, bool>, SyntheticScan> made;
  auto key = std::make_pair(points, mesh);
  if (!made.count(key)) {
    SyntheticScanOptions o;
    o.targetPoints = points;
    o.asMesh = mesh;
    made[key] = makeSyntheticScan(generic(), o);
  }
  return made[key];
}

/// A million-point scan written once in the given format.
std::filesystem::path millionPointFile(const std::string& name, bool ascii) {
  const auto path = std::filesystem::temp_directory_path() / ("thead-mesh-bench-" + name);
  if (!std::filesystem::exists(path)) writeScan(scanOf(1'250'000, true).scan, path, ascii);
  return path;
}

void readFile(benchmark::State& state, const std::string& name, bool ascii) {
  const auto path = millionPointFile(name, ascii);
  size_t points = 0;
  for (auto _ : state) {
    auto r = readScan(path);
    points = r.scan.points.size();
    benchmark::DoNotOptimize(r.scan.points.data());
  }
  state.counters["points"] = double(points);
  state.counters["MB"] = double(std::filesystem::file_size(path)) / 1e6;
}

void BM_ReadPlyBinaryMillion(benchmark::State& s) { readFile(s, "million.ply", false); }
void BM_ReadPlyAsciiMillion(benchmark::State& s) { readFile(s, "million-ascii.ply", true); }
void BM_ReadObjMillion(benchmark::State& s) { readFile(s, "million.obj", false); }

void BM_FitScan(benchmark::State& state) {
  const auto& syn = scanOf(size_t(state.range(0)), true);
  ScanFitOptions o;
  o.refine = state.range(1) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(fitHeadToScan(generic(), syn.scan, syn.pairs, o).distance.mean);
  state.counters["points"] = double(syn.scan.points.size());
}

void BM_ProposeLandmarks(benchmark::State& state) {
  const auto& syn = scanOf(size_t(state.range(0)), true);
  for (auto _ : state) benchmark::DoNotOptimize(proposeLandmarks(syn.scan, generic()).pairs.size());
}

}  // namespace

BENCHMARK(BM_ReadPlyBinaryMillion)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadPlyAsciiMillion)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ReadObjMillion)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FitScan)
    ->Args({100'000, 0})
    ->Args({100'000, 1})
    ->Args({200'000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_ProposeLandmarks)->Arg(100'000)->Unit(benchmark::kMillisecond)->Iterations(2);
