// thead session head SESSION [-o DIR] [--head DIR]: the talent's head from the recordings when
// there is no scan: the feature points' 3D positions by bundle adjustment over the analysed
// frames (core/analysis/FeatureBundle.h), then the head model fitted to them (mesh/ScanFit.h,
// the similarity and the cylindrical interpolation: there is no surface to refine on).
#include <cstdio>
#include <filesystem>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/FeatureBundle.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/mesh/ScanFit.h"

namespace thead::app {
namespace fs = std::filesystem;
namespace {

struct HeadArgs {
  std::string session, out, head;
  core::FeatureBundleOptions options;
};

int runSessionHead(const HeadArgs& a) {
  const core::Session session = core::Session::open(a.session);
  const fs::path priorDir = a.head.empty() ? mesh::genericHeadModelDir() : fs::path(a.head);
  const core::HeadModel prior = mesh::readHeadModel(priorDir);
  std::vector<core::FaceTrack> tracks;
  size_t missing = 0;
  for (const auto& s : session.sentences()) {
    const fs::path csv = session.analysisCsv(s.id);
    if (!fs::exists(csv)) {
      ++missing;
      continue;
    }
    tracks.push_back(core::readFaceTrackCsv(csv));
  }
  if (tracks.empty()) throw core::DataError("no sentence of the session is analysed: run thead analyze SESSION first");
  if (missing) std::printf("%zu sentences not analysed, left out\n", missing);
  ConsoleProgress progress;
  const auto r = core::adjustFeaturePoints(tracks, cameraOf(session), prior.landmarkPositions(a.options.points),
                                           a.options, &progress);
  if (r.cancelled) return 1;
  std::printf("%zu frames, %zu observations (%zu left out as outliers), head turns spread %.1f degrees\n", r.frames,
              r.observations, r.outliers, r.poseSpreadDeg);
  std::printf("reprojection error: %.2f px with the head's points, %.2f px with the adjusted ones\n", r.rmsBeforePx,
              r.rmsAfterPx);
  std::printf("%-18s %24s %24s %8s\n", "point", "head's (mm)", "adjusted (mm)", "moved");
  std::vector<mesh::LandmarkPair> pairs;
  for (size_t i = 0; i < r.names.size(); ++i) {
    const auto &p = r.prior[i], &q = r.points[i];
    std::printf("%-18s %7.1f %7.1f %7.1f  %7.1f %7.1f %7.1f %7.2f\n", r.names[i].c_str(), p.x, p.y, p.z, q.x, q.y, q.z,
                glm::length(q - p));
    pairs.push_back({r.names[i], q});
  }
  // The head fitted to the points: the similarity and the thesis's interpolation.
  mesh::Scan points;
  for (const auto& p : pairs) points.points.emplace_back(p.scan);
  mesh::ScanFitOptions fo;
  fo.refine = false;
  auto fit = mesh::fitHeadToScan(prior, points, pairs, fo);
  fit.head.name = session.root().filename().string() + " (from the recordings)";
  if (auto p = fit.head.problem()) throw core::DataError("the fitted head is not valid (" + *p + "); nothing written");
  const fs::path out = a.out.empty() ? session.root() / "head" : fs::path(a.out);
  mesh::writeHeadModel(fit.head, out);
  std::printf("head written to %s%s\n", out.c_str(),
              a.out.empty() ? " (the session's head: thead analyze and build-db use it)" : "");
  return 0;
}

}  // namespace

void addSessionHeadCommand(CLI::App& session, CommandRun& run) {
  auto a = std::make_shared<HeadArgs>();
  CLI::App* c = session.add_subcommand("head",
                                       "The talent's head from the analysed recordings (no scan): feature points by "
                                       "bundle adjustment, the head fitted to them");
  c->add_option("SESSION", a->session, "session folder (analysed)")->required();
  c->add_option("-o,--output", a->out, "head model folder to write (default: SESSION/head)");
  c->add_option("--head", a->head, "the head whose points are the prior (default: the generic head)");
  c->add_option("--prior-mm", a->options.priorMm,
                "how far a point may stray from the head's without strong evidence, mm (default 6)")
      ->check(CLI::PositiveNumber);
  c->add_flag("!--asymmetric", a->options.symmetric, "let left and right points differ (default: mirror images)");
  c->add_option("--frames", a->options.maxFrames, "frames used at most, spread over the session (default 4000)")
      ->check(CLI::Range(30, 1000000));
  c->callback([a, &run] { run = [a] { return runSessionHead(*a); }; });
}

}  // namespace thead::app
