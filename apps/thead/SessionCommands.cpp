// thead session import SRC -o SESSION [--layout grid|plain] | thead session status SESSION
#include <algorithm>
#include <cstdio>
#include <map>
#include <mutex>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/PlosiveCheck.h"
#include "thead/base/Error.h"
#include "thead/session/Import.h"

namespace thead::app {
namespace {

struct ImportArgs {
  std::string source, session, layout = "plain", name;
  int jobs = 0;
  bool copy = false;
};

int runImport(const ImportArgs& a) {
  core::ImportOptions o;
  if (a.layout == "grid")
    o.layout = core::ImportLayout::Grid;
  else if (a.layout == "plain")
    o.layout = core::ImportLayout::Plain;
  else
    throw core::DataError("unknown layout \"" + a.layout + "\" (grid or plain)");
  o.batch.jobs = a.jobs;
  o.link = !a.copy;
  o.sessionName = a.name;
  std::mutex printing;
  core::ImportReport r;
  {
    ConsoleProgress progress;
    r = core::importRecordings(a.source, a.session, o, progress, [&](const core::BatchFailure& f) {
      std::lock_guard<std::mutex> lock(printing);
      std::fprintf(stderr, "\r\033[Kleft out: %s\n", f.message.c_str());
    });
  }
  std::printf("%s\n", r.batch.summary().c_str());
  std::printf("found %d recording(s); %d left out; the session now holds %d sentence(s): %s\n", r.found,
              static_cast<int>(r.leftOut.size()), r.imported, a.session.c_str());
  return r.batch.cancelled ? 1 : 0;
}

int runStatus(const std::string& dir) {
  core::Session s = core::Session::open(dir);
  std::map<std::string, std::map<core::StepStatus, int>> counts;
  std::vector<std::pair<std::string, std::string>> failures;
  int64_t frames = 0;
  double seconds = 0;
  for (const auto& st : s.sentences()) {
    frames += st.frames;
    seconds += st.duration;
    for (const auto& [step, state] : st.steps) {
      ++counts[step][state.status];
      if (state.status == core::StepStatus::Failed) failures.emplace_back(st.id + " (" + step + ")", state.message);
    }
  }
  std::printf("session %s: %zu sentence(s), %lld frames, %.1f s of video\n", s.name().c_str(), s.sentences().size(),
              static_cast<long long>(frames), seconds);
  for (const auto& [step, c] : counts) {
    auto get = [&](core::StepStatus x) {
      auto it = c.find(x);
      return it == c.end() ? 0 : it->second;
    };
    int pending = static_cast<int>(s.sentences().size()) - get(core::StepStatus::Done) - get(core::StepStatus::Failed);
    std::printf("  %-10s %5d done %5d failed %5d pending\n", step.c_str(), get(core::StepStatus::Done),
                get(core::StepStatus::Failed), pending);
  }
  for (const auto& [who, why] : failures) std::printf("  failed: %s: %s\n", who.c_str(), why.c_str());
  return 0;
}

struct PlosiveArgs {
  std::string session, set;
  std::vector<std::string> only;
};

int runPlosives(const PlosiveArgs& a) {
  if (!a.set.empty() && a.set != "sentence" && a.set != "session")
    throw core::DataError("--set takes \"sentence\" or \"session\", not \"" + a.set + "\"");
  core::Session s = core::Session::open(a.session);
  core::SessionPlosiveReport r;
  {
    ConsoleProgress progress;
    r = core::checkSessionPlosives(s, a.only, progress);
  }
  std::printf("%-12s %8s %8s %12s\n", "sentence", "plosives", "measured", "offset_ms");
  for (const auto& c : r.sentences) {
    if (c.medianOffset)
      std::printf("%-12s %8zu %8d %12.1f\n", c.id.c_str(), c.plosives, c.measured, 1000 * c.medianOffset->count());
    else
      std::printf("%-12s %8zu %8d %12s\n", c.id.c_str(), c.plosives, c.measured, "-");
    if (a.set == "sentence" && c.medianOffset) s.find(c.id)->avOffset = c.medianOffset;
  }
  for (const auto& f : r.failures) std::fprintf(stderr, "%s: %s\n", f.id.c_str(), f.message.c_str());
  const int status = r.failures.empty() ? 0 : 1;
  if (!r.median()) {
    std::printf("no plosive measured\n");
    return status;
  }
  std::printf("all: %zu of %zu plosives measured; offset (video late, ms) median %.1f, quartiles %.1f .. %.1f\n",
              r.offsets.size(), r.plosives, 1000 * r.median()->count(), 1000 * r.quantile(0.25)->count(),
              1000 * r.quantile(0.75)->count());
  if (a.set == "session") s.setAvOffset(*r.median());
  if (!a.set.empty()) {
    s.save();
    std::printf("set the %s offset%s in %s\n", a.set.c_str(), a.set == "session" ? "" : "s", s.manifestPath().c_str());
  }
  return status;
}

}  // namespace

void addSessionCommands(CLI::App& app, CommandRun& run) {
  CLI::App* session = app.add_subcommand("session", "Recording sessions: import recordings, show their status");
  session->require_subcommand(1);

  auto ia = std::make_shared<ImportArgs>();
  CLI::App* imp = session->add_subcommand("import", "Import a folder of recordings into a session");
  imp->add_option("SRC", ia->source, "folder of recordings")->required();
  imp->add_option("-o,--output", ia->session, "session folder (created, or resumed if it exists)")->required();
  imp->add_option("--layout", ia->layout,
                  "plain: video files with NAME.txt transcripts (and optional NAME.wav); grid: NAME.mpg + NAME.align");
  imp->add_option("--jobs", ia->jobs, "parallel jobs (default: one per core)")->check(CLI::Range(0, 256));
  imp->add_option("--name", ia->name, "session name (default: the folder's name)");
  imp->add_flag("--copy", ia->copy, "always copy files (default: hard-link when possible)");
  imp->callback([ia, &run] { run = [ia] { return runImport(*ia); }; });

  auto dir = std::make_shared<std::string>();
  CLI::App* st = session->add_subcommand("status", "Counts per processing step and the failures with reasons");
  st->add_option("SESSION", *dir, "session folder")->required();
  st->callback([dir, &run] { run = [dir] { return runStatus(*dir); }; });

  auto pa = std::make_shared<PlosiveArgs>();
  CLI::App* pl = session->add_subcommand(
      "plosives", "Audio/video offset from the plosives b, p: lips parting against the burst (thesis 2.5)");
  pl->add_option("SESSION", pa->session, "session folder (labelled and analysed)")->required();
  pl->add_option("--only", pa->only, "sentence ids (default: all)");
  pl->add_option("--set", pa->set,
                 "save the measured offset: sentence (each its own median) or session (the median of all)");
  pl->callback([pa, &run] { run = [pa] { return runPlosives(*pa); }; });

  addLabelSessionCommand(*session, run);
  addSessionHeadCommand(*session, run);
}

}  // namespace thead::app
