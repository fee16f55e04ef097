// thead session import SRC -o SESSION [--layout grid|plain] | thead session status SESSION
#include <cstdio>
#include <map>
#include <mutex>

#include "Commands.h"
#include "ConsoleProgress.h"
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
  if (a.layout == "grid") o.layout = core::ImportLayout::Grid;
  else if (a.layout == "plain") o.layout = core::ImportLayout::Plain;
  else throw core::DataError("unknown layout \"" + a.layout + "\" (grid or plain)");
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
    auto get = [&](core::StepStatus x) { auto it = c.find(x); return it == c.end() ? 0 : it->second; };
    int pending = static_cast<int>(s.sentences().size()) - get(core::StepStatus::Done) - get(core::StepStatus::Failed);
    std::printf("  %-10s %5d done %5d failed %5d pending\n", step.c_str(), get(core::StepStatus::Done),
                get(core::StepStatus::Failed), pending);
  }
  for (const auto& [who, why] : failures) std::printf("  failed: %s: %s\n", who.c_str(), why.c_str());
  return 0;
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

  addLabelSessionCommand(*session, run);
}

}  // namespace thead::app
