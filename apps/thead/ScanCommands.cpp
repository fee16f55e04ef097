// thead scan info|landmarks|fit|synth: reading a talent's 3D scan, proposing its landmarks,
// fitting the head model to it (thesis §2.4.7, §4.1.1), making synthetic scans with known truth.
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "ScanPicture.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanFit.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/ScanLandmarks.h"
#include "thead/mesh/SyntheticScan.h"

namespace thead::app {
namespace fs = std::filesystem;
namespace {

struct ScanArgs {
  std::string scan, units, landmarks, head, out, report, picture, up;
  bool noRefine = false, cloud = false, ascii = false;
  double scaleMm = 2.0;
  uint32_t seed = 1;
  size_t points = 100000;
  double deformationMm = 10.0, noiseMm = 0.5, holes = 0.2;
};

mesh::ScanReadResult readTheScan(const ScanArgs& a) {
  mesh::ScanReadOptions o;
  if (!a.units.empty()) {
    o.units = mesh::parseUnit(a.units);
    if (!o.units) throw core::DataError("unknown --units \"" + a.units + "\": mm, cm, m or in");
  }
  ConsoleProgress progress;
  auto r = mesh::readScan(a.scan, o, &progress);
  std::printf("%s: %s, %zu points, %zu triangles%s%s%s%s\n", a.scan.c_str(), r.format.c_str(), r.scan.points.size(),
              r.scan.triangles.size(), r.scan.normals.empty() ? "" : ", normals",
              r.scan.colours.empty() ? "" : ", colours", r.scan.texcoords.empty() ? "" : ", texture coordinates",
              r.scan.texture.empty() ? "" : (", texture " + r.scan.texture.filename().string()).c_str());
  std::printf("units: %s\n", r.unitsReason.c_str());
  if (r.droppedPoints) std::printf("%zu points marked missing (NaN) were left out\n", r.droppedPoints);
  return r;
}

/// --up: "+y", "-z"...; empty: zero (searched).
glm::dvec3 upAxis(const std::string& s) {
  if (s.empty()) return glm::dvec3(0.0);
  if (s.size() != 2 || (s[0] != '+' && s[0] != '-') || s[1] < 'x' || s[1] > 'z')
    throw core::DataError("--up is one of +x, -x, +y, -y, +z, -z, not \"" + s + "\"");
  glm::dvec3 v(0.0);
  v[s[1] - 'x'] = s[0] == '+' ? 1.0 : -1.0;
  return v;
}

core::HeadModel theHead(const ScanArgs& a) {
  return mesh::readHeadModel(a.head.empty() ? mesh::genericHeadModelDir() : fs::path(a.head));
}

int runInfo(const ScanArgs& a) {
  auto r = readTheScan(a);
  auto [lo, hi] = r.scan.bounds();
  std::printf("bounds (mm): x %.1f..%.1f, y %.1f..%.1f, z %.1f..%.1f\n", lo.x, hi.x, lo.y, hi.y, lo.z, hi.z);
  if (!a.picture.empty()) {
    writeScanViews(r.scan, a.picture);
    std::printf("views written to %s\n", a.picture.c_str());
  }
  return 0;
}

int runLandmarks(const ScanArgs& a) {
  auto r = readTheScan(a);
  mesh::LandmarkProposalOptions o;
  o.refine = !a.noRefine;
  o.up = upAxis(a.up);
  ConsoleProgress progress;
  auto p = mesh::proposeLandmarks(r.scan, theHead(a), o, &progress);
  mesh::writeLandmarkPairs(p.pairs, a.out);
  std::printf("%zu landmarks proposed: %s\n", p.pairs.size(), p.how.c_str());
  std::printf("written to %s (mm); check and move them in thead-scanfit or any editor, then thead scan fit\n",
              a.out.c_str());
  return 0;
}

void printReport(const mesh::ScanFitReport& f) {
  std::printf("similarity: scale %.4f, translation (%.1f, %.1f, %.1f) mm\n", f.similarity.scale,
              f.similarity.translation.x, f.similarity.translation.y, f.similarity.translation.z);
  std::printf("%-18s %12s %10s\n", "landmark", "aligned mm", "fitted mm");
  for (const auto& l : f.landmarks)
    std::printf("%-18s %12.2f %10.2f\n", l.name.c_str(), l.afterSimilarityMm, l.fittedMm);
  std::printf("scan to fitted surface over the face (%zu points): mean %.2f, median %.2f, 95%% %.2f, max %.2f mm\n",
              f.distance.points, f.distance.mean, f.distance.median, f.distance.p95, f.distance.max);
  for (const auto& s : f.stages) std::printf("  %-28s %8.3f s\n", s.name.c_str(), s.seconds);
  for (const auto& w : f.warnings) std::printf("warning: %s\n", w.c_str());
}

void writeReportJson(const mesh::ScanFitReport& f, const fs::path& path, const std::string& scan) {
  nlohmann::json j{{"format", "thead-scan-fit-report"}, {"version", 1}, {"scan", scan}};
  j["similarity"] = {
      {"scale", f.similarity.scale},
      {"translation_mm", {f.similarity.translation.x, f.similarity.translation.y, f.similarity.translation.z}}};
  for (const auto& l : f.landmarks)
    j["landmarks"].push_back({{"name", l.name}, {"aligned_mm", l.afterSimilarityMm}, {"fitted_mm", l.fittedMm}});
  j["distance_mm"] = {{"points", f.distance.points},
                      {"mean", f.distance.mean},
                      {"median", f.distance.median},
                      {"p95", f.distance.p95},
                      {"max", f.distance.max}};
  for (const auto& s : f.stages) j["stages"].push_back({{"name", s.name}, {"seconds", s.seconds}});
  j["warnings"] = f.warnings;
  std::ofstream o(path);
  o << j.dump(2) << '\n';
  if (!o) throw core::IoError("cannot write the report", core::ErrorContext::inFile(path));
}

int runFit(const ScanArgs& a) {
  auto r = readTheScan(a);
  const core::HeadModel head = theHead(a);
  std::vector<mesh::LandmarkPair> pairs;
  if (a.landmarks.empty()) {
    ConsoleProgress progress;
    mesh::LandmarkProposalOptions po;
    po.up = upAxis(a.up);
    auto p = mesh::proposeLandmarks(r.scan, head, po, &progress);
    pairs = p.pairs;
    std::printf("no --landmarks: the proposals used (%s)\n", p.how.c_str());
  } else {
    pairs = mesh::readLandmarkPairs(a.landmarks, r.units);
    std::printf("%zu landmark pairs from %s\n", pairs.size(), a.landmarks.c_str());
  }
  mesh::ScanFitOptions o;
  o.refine = !a.noRefine;
  ConsoleProgress progress;
  auto f = mesh::fitHeadToScan(head, r.scan, pairs, o, &progress);
  f.head.name = fs::path(a.scan).stem().string();
  printReport(f);
  if (!a.report.empty()) writeReportJson(f, a.report, a.scan);
  if (!a.picture.empty()) {
    writeFitPicture(r.scan, f, a.scaleMm, a.picture);
    std::printf("picture written to %s\n", a.picture.c_str());
  }
  if (auto p = f.head.problem()) throw core::DataError("the fitted head is not valid (" + *p + "); no head written");
  mesh::writeHeadModel(f.head, a.out);
  std::printf("fitted head written to %s (check it with thead model check; use it with build-db --head)\n",
              a.out.c_str());
  return 0;
}

int runSynth(const ScanArgs& a) {
  mesh::SyntheticScanOptions o;
  o.seed = a.seed, o.targetPoints = a.points, o.deformationMm = a.deformationMm, o.noiseMm = a.noiseMm,
  o.holeFraction = a.holes, o.asMesh = !a.cloud;
  if (!o.isValid()) throw core::DataError("invalid synthetic scan options (points >= 100, holes below 0.9)");
  auto s = mesh::makeSyntheticScan(theHead(a), o);
  mesh::writeScan(s.scan, a.out, a.ascii);
  std::printf("synthetic scan of %zu points, %zu triangles written to %s\n", s.scan.points.size(),
              s.scan.triangles.size(), a.out.c_str());
  if (!a.landmarks.empty()) {
    mesh::writeLandmarkPairs(s.pairs, a.landmarks);
    std::printf("its true landmarks written to %s\n", a.landmarks.c_str());
  }
  if (!a.report.empty()) {
    mesh::writeHeadModel(s.truth, a.report);
    std::printf("its true head written to %s\n", a.report.c_str());
  }
  return 0;
}

void unitsOption(CLI::App* c, ScanArgs& a) {
  c->add_option("--units", a.units, "the scan file's unit: mm, cm, m or in (default: guessed from the size of a head)");
}

}  // namespace

void addScanCommands(CLI::App& app, CommandRun& run) {
  CLI::App* scan = app.add_subcommand("scan", "A talent's 3D scan: read it, propose its landmarks, fit the head to it");
  scan->require_subcommand(1);
  auto a = std::make_shared<ScanArgs>();
  const char* formats = "scan file: PLY, OBJ, OFF, STL, PCD, XYZ/ASC/PTS/TXT/CSV or VTK legacy";

  CLI::App* info = scan->add_subcommand("info", "What a scan file holds: format, points, attributes, units, bounds");
  info->add_option("SCAN", a->scan, formats)->required();
  unitsOption(info, *a);
  info->add_option("--picture", a->picture, "write six views of the scan to this image");
  info->callback([a, &run] { run = [a] { return runInfo(*a); }; });

  CLI::App* lm = scan->add_subcommand("landmarks", "Propose where the head model's landmarks are on the scan");
  lm->add_option("SCAN", a->scan, formats)->required();
  lm->add_option("-o,--output", a->out, "landmark file to write (.json or .csv; mm)")->required();
  unitsOption(lm, *a);
  lm->add_option("--head", a->head, "head model folder (default: the generic head)");
  lm->add_flag("--no-refine", a->noRefine, "the rigid alignment's places only (no surface fit)");
  lm->add_option("--up", a->up, "the scan's up axis in its file (+y, -z...; default: searched, +y preferred)");
  lm->callback([a, &run] { run = [a] { return runLandmarks(*a); }; });

  CLI::App* fit = scan->add_subcommand("fit", "Fit the head model to the scan and write the fitted head folder");
  fit->add_option("SCAN", a->scan, formats)->required();
  fit->add_option(
      "--landmarks", a->landmarks,
      "landmark pairs (.json or .csv: name,x,y,z in the scan's units unless the file says its own; default: the "
      "automatic proposals)");
  fit->add_option("-o,--output", a->out, "head model folder to write")->required();
  unitsOption(fit, *a);
  fit->add_option("--head", a->head, "head model to fit (default: the generic head)");
  fit->add_option("--up", a->up, "without --landmarks: the scan's up axis (+y, -z...; default: searched)");
  fit->add_flag("--no-refine", a->noRefine, "the thesis's fit only: similarity and cylindrical interpolation, no ICP");
  fit->add_option("--report", a->report, "write the fit's report as JSON");
  fit->add_option("--picture", a->picture, "write the scan, the fitted head and its residual colours to this image");
  fit->add_option("--scale-mm", a->scaleMm, "the residual colours' full scale, mm (default 2)")
      ->check(CLI::PositiveNumber);
  fit->callback([a, &run] { run = [a] { return runFit(*a); }; });

  CLI::App* syn = scan->add_subcommand("synth", "Make a synthetic scan of a deformed head with known truth");
  syn->add_option("-o,--output", a->out, "scan to write (.ply or .obj)")->required();
  syn->add_option("--landmarks", a->landmarks, "also write its true landmarks here (.json or .csv)");
  syn->add_option("--truth", a->report, "also write its true head folder here");
  syn->add_option("--head", a->head, "head model to deform (default: the generic head)");
  syn->add_option("--seed", a->seed, "random seed (default 1)");
  syn->add_option("--points", a->points, "points before holes, about (default 100000)")
      ->check(CLI::Range(100, 50000000));
  syn->add_option("--deformation-mm", a->deformationMm, "largest displacement of the random field (default 10)")
      ->check(CLI::NonNegativeNumber);
  syn->add_option("--noise-mm", a->noiseMm, "range noise, standard deviation (default 0.5)")
      ->check(CLI::NonNegativeNumber);
  syn->add_option("--holes", a->holes, "fraction of the surface cut away (default 0.2)")->check(CLI::Range(0.0, 0.89));
  syn->add_flag("--cloud", a->cloud, "a point cloud (no triangles)");
  syn->add_flag("--ascii", a->ascii, "ASCII PLY");
  syn->callback([a, &run] { run = [a] { return runSynth(*a); }; });
}

}  // namespace thead::app
