// The scan fitter: Umeyama, the fit on synthetic scans with known truth, the landmark proposals,
// landmark files, bad input, the Cyberware scan.
#include <cstdio>
#include <fstream>
#include <random>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanFit.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/ScanLandmarks.h"
#include "thead/mesh/SyntheticScan.h"

using namespace thead::mesh;
using thead::test::TempDir;

namespace {
// The goals on synthetic scans (10 mm field, 0.5 mm noise, 20% holes, moved).
constexpr double kSurfaceMeanMm = 0.5;  ///< fitted surface to the noise-free scan, mean
constexpr double kLandmarkMm = 1.0;     ///< every landmark, fitted to true
// Proposals on synthetic scans (measured medians 4-10 mm, worst 8-20: the field moves landmarks
// within the surface, which the surface alone cannot tell; the technician corrects them).
constexpr double kProposalMedianMm = 12.0;
constexpr double kProposalWorstMm = 25.0;
// Measured on the Cyberware scan (mean 0.62, median 0.29 mm): a margin, not a goal.
constexpr double kCyberwareMeanMm = 1.0;
constexpr double kCyberwareMedianMm = 0.5;

const thead::core::HeadModel& generic() {
  static const thead::core::HeadModel m = readHeadModel(genericHeadModelDir());
  return m;
}

/// The noise-free scan points over the report's face region, in the fitted head's frame.
std::vector<glm::vec3> faceInHeadFrame(const std::vector<glm::vec3>& pts, const ScanFitReport& r) {
  std::vector<glm::vec3> out;
  const Similarity& s = r.similarity;
  for (const auto& p : pts) {
    glm::dvec3 q = glm::transpose(s.rotation) * (glm::dvec3(p) - s.translation);
    if (q.x >= r.faceLow.x && q.x <= r.faceHigh.x && q.y >= r.faceLow.y && q.y <= r.faceHigh.y && q.z > r.faceFrontZ)
      out.emplace_back(q);
  }
  return out;
}

double worstLandmark(const ScanFitReport& r) {
  double w = 0;
  for (const auto& l : r.landmarks) w = std::max(w, l.fittedMm);
  return w;
}

class CancelAfter final : public thead::core::ProgressSink {
 public:
  explicit CancelAfter(int n) : left_(n) {}
  void report(double, std::string_view) override { --left_; }
  bool cancelRequested() const override { return left_ <= 0; }

 private:
  int left_;
};
}  // namespace

TEST(ScanFit, UmeyamaRecoversASimilarityAndRefusesTooFewOrCollinearPairs) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-100, 100);
  Similarity truth;
  truth.scale = 1.23;
  const double a = 0.7;
  truth.rotation = glm::dmat3(glm::dvec3(std::cos(a), 0, -std::sin(a)), glm::dvec3(0, 1, 0),
                              glm::dvec3(std::sin(a), 0, std::cos(a)));
  truth.translation = {10, -20, 30};
  std::vector<glm::dvec3> from, to;
  for (int i = 0; i < 6; ++i) from.push_back({u(rng), u(rng), u(rng)}), to.push_back(truth.apply(from.back()));
  Similarity s = similarityFromPairs(from, to);
  EXPECT_NEAR(s.scale, truth.scale, 1e-9);
  for (size_t i = 0; i < from.size(); ++i) EXPECT_LT(glm::length(s.apply(from[i]) - to[i]), 1e-6);
  EXPECT_THROW(similarityFromPairs({from.begin(), from.begin() + 3}, {to.begin(), to.begin() + 3}),
               thead::core::DataError);
  std::vector<glm::dvec3> line;
  for (int i = 0; i < 5; ++i) line.push_back({double(i), 2.0 * i, 0});
  EXPECT_THROW(similarityFromPairs(line, line), thead::core::DataError);
}

class SyntheticFit : public ::testing::TestWithParam<std::tuple<uint32_t, bool>> {};

TEST_P(SyntheticFit, MeetsTheSurfaceAndLandmarkGoals) {
  SyntheticScanOptions so;
  so.seed = std::get<0>(GetParam());
  so.asMesh = std::get<1>(GetParam());
  const auto syn = makeSyntheticScan(generic(), so);
  for (bool refine : {false, true}) {
    ScanFitOptions o;
    o.refine = refine;
    const auto r = fitHeadToScan(generic(), syn.scan, syn.pairs, o);
    const auto clean = distanceToSurface(faceInHeadFrame(syn.clean, r), r.head);
    std::printf(
        "seed %u %s %s: scan->fit mean %.3f p95 %.3f; clean->fit mean %.3f p95 %.3f over %zu; landmarks <= %.3f mm\n",
        so.seed, so.asMesh ? "mesh" : "cloud", refine ? "refined" : "interpolated", r.distance.mean, r.distance.p95,
        clean.mean, clean.p95, clean.points, worstLandmark(r));
    EXPECT_FALSE(r.head.problem()) << *r.head.problem();
    EXPECT_LE(worstLandmark(r), kLandmarkMm);
    if (refine) EXPECT_LE(clean.mean, kSurfaceMeanMm);
    EXPECT_GT(clean.points, syn.scan.points.size() / 5);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, SyntheticFit,
                         ::testing::Values(std::make_tuple(1u, true), std::make_tuple(2u, true),
                                           std::make_tuple(3u, false)));

TEST(ScanFit, ProposalsFindTheFaceOnAnUprightScanTurnedAnyWay) {
  for (uint32_t seed : {4u, 5u, 6u, 7u, 8u, 9u}) {
    SyntheticScanOptions so;
    so.seed = seed;
    so.targetPoints = 40000;
    so.maxTiltDeg = 30;
    const auto syn = makeSyntheticScan(generic(), so);
    const auto p = proposeLandmarks(syn.scan, generic());
    ASSERT_EQ(p.pairs.size(), syn.pairs.size());
    std::vector<double> e;
    for (size_t i = 0; i < p.pairs.size(); ++i) e.push_back(glm::length(p.pairs[i].scan - syn.pairs[i].scan));
    std::sort(e.begin(), e.end());
    std::printf("seed %u: proposals' error median %.2f, worst %.2f mm (%s)\n", seed, e[e.size() / 2], e.back(),
                p.how.c_str());
    EXPECT_LT(e[e.size() / 2], kProposalMedianMm) << p.how;
    EXPECT_LT(e.back(), kProposalWorstMm) << p.how;
  }
}

TEST(ScanFit, BadPairsAndScansAreClearErrors) {
  const auto syn = makeSyntheticScan(generic(), {});
  auto pairs = syn.pairs;
  auto expectError = [&](const std::vector<LandmarkPair>& p, const Scan& s, const char* part) {
    try {
      fitHeadToScan(generic(), s, p);
      ADD_FAILURE() << "no error; expected " << part;
    } catch (const thead::core::DataError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectError({pairs.begin(), pairs.begin() + 3}, syn.scan, "at least 4 landmark pairs");
  auto unknown = pairs;
  unknown[0].name = "ear-lobe";
  expectError(unknown, syn.scan, "\"ear-lobe\" is not a landmark");
  auto twice = pairs;
  twice[1].name = twice[0].name;
  expectError(twice, syn.scan, "paired twice");
  auto nan = pairs;
  nan[2].scan.x = std::nan("");
  expectError(nan, syn.scan, "not a finite point");
  expectError(pairs, Scan{}, "no points");
}

TEST(ScanFit, CancelStopsTheRefinementAndSaysSo) {
  const auto syn = makeSyntheticScan(generic(), {});
  CancelAfter cancel(6);
  const auto r = fitHeadToScan(generic(), syn.scan, syn.pairs, {}, &cancel);
  EXPECT_TRUE(r.cancelled);
}

TEST(ScanLandmarkFiles, RoundTripJsonAndCsvAndTellBadLines) {
  TempDir dir;
  std::vector<LandmarkPair> pairs{{"nose-tip", {1.5, 2.5, 3.5}}, {"mouth-left", {-10, 20, 30}}};
  for (const char* name : {"l.json", "l.csv"}) {
    writeLandmarkPairs(pairs, dir / name);
    auto back = readLandmarkPairs(dir / name, LengthUnit::Millimetre);
    ASSERT_EQ(back.size(), 2u) << name;
    EXPECT_EQ(back[1].name, "mouth-left");
    EXPECT_NEAR(back[0].scan.z, 3.5, 1e-9);
  }
  // A CSV picked in another tool is in the scan's units; the JSON says its own.
  { std::ofstream(dir / "m.csv") << "name,x,y,z\nnose-tip,0.1,0.2,0.3\n"; }
  EXPECT_NEAR(readLandmarkPairs(dir / "m.csv", LengthUnit::Metre)[0].scan.y, 200.0, 1e-9);
  EXPECT_NEAR(readLandmarkPairs(dir / "l.json", LengthUnit::Metre)[0].scan.x, 1.5, 1e-9);
  EXPECT_NEAR(readLandmarkPairs(dir / "l.csv", LengthUnit::Metre)[0].scan.x, 1.5, 1e-9);  // "# units: mm"
  auto expectError = [&](const char* name, const std::string& text, const std::string& part) {
    { std::ofstream(dir / name) << text; }
    try {
      readLandmarkPairs(dir / name, LengthUnit::Millimetre);
      ADD_FAILURE() << name;
    } catch (const thead::core::DataError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expectError("a.csv", "name,x,y,z\nnose-tip,1,2\n", "a.csv:2: a line is name,x,y,z");
  expectError("b.csv", "nose-tip,1,two,3\n", "b.csv:1: \"two\" is not a number");
  expectError("c.csv", "nose-tip,1,2,3\nnose-tip,1,2,3\n", "given twice");
  expectError("d.json", "{\"format\": \"thead-scan-landmarks\", \"landmarks\": [{\"name\": \"x\"}]}", "malformed");
  expectError("e.json", "[1, 2]", "not a landmark file");
  expectError("f.json", "{\"format\": \"thead-scan-landmarks\", \"units\": \"furlong\", \"landmarks\": []}",
              "unknown units");
}

TEST(ScanFit, TheCyberwareScanFromItsProposals) {
  THEAD_REQUIRE_SHARED_DATA(path, "scans/fran_cut.vtk");
  const auto scan = readScan(path).scan;
  const auto p = proposeLandmarks(scan, generic());
  const auto r = fitHeadToScan(generic(), scan, p.pairs);
  std::printf("Cyberware: %s; face mean %.2f median %.2f p95 %.2f mm over %zu points\n", p.how.c_str(), r.distance.mean,
              r.distance.median, r.distance.p95, r.distance.points);
  EXPECT_LE(r.distance.mean, kCyberwareMeanMm);
  EXPECT_LE(r.distance.median, kCyberwareMedianMm);
  EXPECT_GT(r.distance.points, scan.points.size() / 3);
  ASSERT_FALSE(r.head.problem()) << *r.head.problem();
  // Upright and facing the scan's face: the file's +y is up; the nose is the scan's.
  EXPECT_GT(r.similarity.rotation[1].y, 0.9);
  TempDir dir;
  writeHeadModel(r.head, dir / "head");
  EXPECT_FALSE(readHeadModel(dir / "head").problem());
}
