// thead model generate|check, thead talent record|sheet: the generic head model and the
// virtual talent.
#include <chrono>
#include <cstdio>
#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/FaceTrack.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/GenericHead.h"
#include "thead/model/MaskContours.h"
#include "thead/session/Session.h"
#include "thead/talent/RecordTalent.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

int runGenerate(const std::string& out) {
  core::HeadModel m = core::buildGenericHead();
  mesh::writeHeadModel(m, out);
  core::writeMaskContours(core::defaultMaskContours(m), fs::path(out) / core::MaskContours::kFileName);
  std::printf("%s: generic head model, %zu parts, %zu landmarks, mask contours\n", out.c_str(), m.parts.size(),
              m.landmarks.size());
  return 0;
}

int runCheck(const std::string& dir, bool json) {
  core::HeadModel m = mesh::readHeadModel(dir.empty() ? mesh::genericHeadModelDir() : fs::path(dir));
  if (json) {
    std::fputs(m.describeJson().c_str(), stdout);
    return 0;
  }
  std::printf("head model \"%s\" (%s): valid\n", m.name.c_str(), m.units.c_str());
  for (const auto& p : m.parts)
    std::printf("  %-12s parent %-9s %5zu vertices %5zu faces (%zu quads, bent at most %.3f of a diagonal)  %s\n",
                p.name.c_str(), p.parent.empty() ? "-" : p.parent.c_str(), p.vertices.size(), p.faces.size(),
                p.quadCount(), p.maxQuadNonPlanarity(), p.role.c_str());
  std::printf("  %zu landmarks\n", m.landmarks.size());
  return 0;
}

struct RecordArgs {
  std::string out, textFile, size = "640x480", renderer = "auto";
  int sentences = 30, fps = 30, jobs = 0;
  uint64_t seed = 1;
};

int runRecord(const RecordArgs& a) {
  core::TalentRecordOptions o;
  o.fps = a.fps;
  o.seed = a.seed;
  o.jobs = a.jobs;
  if (std::sscanf(a.size.c_str(), "%dx%d", &o.width, &o.height) != 2)
    throw core::DataError("--size must be WIDTHxHEIGHT, e.g. 640x480");
  if (a.renderer == "cpu")
    o.renderer = core::RendererKind::Cpu;
  else if (a.renderer == "opengl")
    o.renderer = core::RendererKind::OpenGl;
  else if (a.renderer != "auto")
    throw core::DataError("--renderer must be auto, cpu or opengl");
  std::vector<std::string> sentences;
  if (!a.textFile.empty()) {
    sentences = core::sentenceLines(core::readTextFile(a.textFile).utf8);
    if (sentences.empty())
      throw core::DataError("the text file has no sentences", core::ErrorContext::inFile(a.textFile));
  } else {
    sentences = core::talentSentences(a.sentences, a.seed);
  }
  core::HeadModel model = mesh::readHeadModel(mesh::genericHeadModelDir());
  core::TalentRecordReport r;
  auto t0 = std::chrono::steady_clock::now();
  {
    ConsoleProgress progress;
    r = core::recordTalentSession(a.out, sentences, model, o, progress, printBatchFailure);
  }
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s\n", r.batch.summary().c_str());
  if (r.frames > 0)
    std::printf(
        "%lld frames %dx%d at %d fps with %s: rendering %.2f ms a frame, TTS + encoding + writing %.2f ms a frame; "
        "%.1f s wall\n",
        static_cast<long long>(r.frames), o.width, o.height, o.fps, r.renderer.c_str(),
        1000 * r.renderSeconds / r.frames, 1000 * r.encodeSeconds / r.frames, wall);
  return r.batch.failed > 0 ? 1 : 0;
}

struct SheetArgs {
  std::string session, out, sentence;
  int count = 12, columns = 4;
};

}  // namespace

int writeTalentSheet(const fs::path& session, const std::string& sentence, const fs::path& out, int frames,
                     int columns) {
  SheetArgs a{session.string(), out.string(), sentence, frames, columns};
  core::Session s = core::Session::open(a.session);
  if (s.sentences().empty())
    throw core::DataError("the session has no sentences", core::ErrorContext::inFile(s.manifestPath()));
  const core::Sentence* sen = a.sentence.empty() ? &s.sentences().front() : s.find(a.sentence);
  if (!sen) throw core::DataError("the session has no sentence \"" + a.sentence + "\"");
  const fs::path csv = s.truthCsv(sen->id);
  core::FaceTrack track = core::readFaceTrackCsv(csv);
  auto reader = core::VideoReader::open(s.resolve(sen->video));
  const int64_t n = std::min<int64_t>(reader->frameCount(), static_cast<int64_t>(track.frames.size()));
  if (n <= 0) throw core::DataError("no frames to show", core::ErrorContext::inFile(s.resolve(sen->video)));
  const int count = static_cast<int>(std::min<int64_t>(a.count, n));
  const int cols = std::min(a.columns, count), rows = (count + cols - 1) / cols;
  cv::Mat first = reader->frame(0);
  const int tw = first.cols / 2, th = first.rows / 2;
  cv::Mat sheet(rows * th, cols * tw, CV_8UC3, cv::Scalar(30, 30, 30));
  for (int i = 0; i < count; ++i) {
    int64_t k = count == 1 ? 0 : i * (n - 1) / (count - 1);
    cv::Mat f = reader->frame(k).clone();
    const core::FaceFrame& t = track.frames[static_cast<size_t>(k)];
    for (size_t p = 0; p < t.points.size(); ++p) {
      cv::Point2d q(t.points[p].x, t.points[p].y);
      const std::string& name = track.pointNames[p];
      cv::Scalar col =
          name.find("lip") != std::string::npos || name.find("mouth") != std::string::npos   ? cv::Scalar(0, 255, 255)
          : name.find("eye") != std::string::npos || name.find("globe") != std::string::npos ? cv::Scalar(0, 255, 0)
          : name.find("brow") != std::string::npos                                           ? cv::Scalar(255, 0, 255)
                                                                                             : cv::Scalar(0, 128, 255);
      cv::drawMarker(f, cv::Point(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y))), col,
                     cv::MARKER_CROSS, 9, 1);
    }
    char label[128];
    std::snprintf(label, sizeof label, "%s #%lld %s  rx %.1f ry %.1f  gap %.1f px", sen->id.c_str(),
                  static_cast<long long>(k), t.phoneme.c_str(), t.pose.rotationDeg.x, t.pose.rotationDeg.y,
                  t.mouthHeightPx);
    cv::putText(f, label, {8, f.rows - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
    cv::Mat small;
    cv::resize(f, small, {tw, th}, 0, 0, cv::INTER_AREA);
    small.copyTo(sheet(cv::Rect((i % cols) * tw, (i / cols) * th, tw, th)));
  }
  if (!cv::imwrite(a.out, sheet))
    throw core::IoError("cannot write the contact sheet", core::ErrorContext::inFile(a.out));
  std::printf("%s: %d frames of %s with the true landmarks\n", a.out.c_str(), count, sen->id.c_str());
  return 0;
}

namespace {
int runSheet(const SheetArgs& a) { return writeTalentSheet(a.session, a.sentence, a.out, a.count, a.columns); }
}  // namespace

void addTalentCommands(CLI::App& app, CommandRun& run) {
  CLI::App* model = app.add_subcommand("model", "The generic head model (thesis §2.3)");
  model->require_subcommand(1);
  auto gen = std::make_shared<std::string>();
  CLI::App* g = model->add_subcommand(
      "generate", "Build the generic head model and write it as a model folder (OBJ parts, model.json)");
  g->add_option("-o,--output", *gen, "model folder to write")->required();
  g->callback([gen, &run] { run = [gen] { return runGenerate(*gen); }; });
  auto chk = std::make_shared<std::pair<std::string, bool>>();
  CLI::App* c = model->add_subcommand("check", "Read and validate a model folder and describe its hierarchy");
  c->add_option("DIR", chk->first, "model folder (default: the generic model in resources/)");
  c->add_flag("--json", chk->second, "print the description as JSON");
  c->callback([chk, &run] { run = [chk] { return runCheck(chk->first, chk->second); }; });

  CLI::App* talent = app.add_subcommand("talent", "The virtual talent: recordings with known truth");
  talent->require_subcommand(1);
  auto ra = std::make_shared<RecordArgs>();
  CLI::App* r =
      talent->add_subcommand("record", "Record a session of the virtual talent (video, audio, transcript, truth CSV)");
  r->add_option("-o,--output", ra->out, "session folder to write (resumes an interrupted recording)")->required();
  auto* n =
      r->add_option("--sentences", ra->sentences, "number of sentences (built-in list, then GRID-grammar sentences)")
          ->check(CLI::Range(1, 10000));
  r->add_option("--text-file", ra->textFile, "sentences to say, one per line")->excludes(n);
  r->add_option("--fps", ra->fps, "frame rate: 60, 30 (default) or 25")->check(CLI::IsMember({25, 30, 60}));
  r->add_option("--size", ra->size, "frame size WIDTHxHEIGHT (default 640x480)");
  r->add_option("--seed", ra->seed, "random seed: the same seed gives the same session");
  r->add_option("--renderer", ra->renderer, "auto (OpenGL when available, default), cpu or opengl");
  r->add_option("--jobs", ra->jobs, "parallel sentences (default: one per core)")->check(CLI::Range(0, 256));
  r->callback([ra, &run] { run = [ra] { return runRecord(*ra); }; });
  auto sa = std::make_shared<SheetArgs>();
  CLI::App* s =
      talent->add_subcommand("sheet", "Contact sheet of a sentence's frames with the true landmarks drawn over them");
  s->add_option("SESSION", sa->session, "virtual-talent session folder")->required();
  s->add_option("-o,--output", sa->out, "PNG to write")->required();
  s->add_option("--sentence", sa->sentence, "sentence id (default: the first)");
  s->add_option("--frames", sa->count, "frames on the sheet (default 12)")->check(CLI::Range(1, 200));
  s->add_option("--columns", sa->columns, "frames per row (default 4)")->check(CLI::Range(1, 20));
  s->callback([sa, &run] { run = [sa] { return runSheet(*sa); }; });
}

}  // namespace thead::app
