// thead session label SESSION [--jobs N]: aligns every sentence through the shared batch
// runner; writes labels/ID.phn (thesis phoneme file) and labels/ID.TextGrid. Where a sentence
// came with word alignments (GRID .align), reports how far the aligned word boundaries are from
// them.
#include <algorithm>
#include <cstdio>
#include <mutex>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/session/BatchRunner.h"
#include "thead/speech/Aligner.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

struct LabelArgs {
  std::string session;
  int jobs = 0;
  bool redo = false;
};

int runLabel(const LabelArgs& a) {
  core::Session session = core::Session::open(a.session);
  const fs::path root = session.root();
  std::mutex statsMutex;
  std::vector<double> wordErrors;  // |aligned - reference| word boundaries, seconds
  core::SentenceWork work = [&](core::Sentence& s) -> core::StepOutcome {
    thread_local std::unique_ptr<core::Aligner> aligner;
    if (!aligner) aligner = std::make_unique<core::Aligner>();
    fs::path audioPath = root / (s.audio.empty() ? s.video : s.audio);
    core::AudioBuffer audio = core::decodeAudio(audioPath);
    core::AlignResult r = aligner->align(audio, s.transcript);
    fs::path phn = fs::path("labels") / (s.id + ".phn");
    fs::path tg = fs::path("labels") / (s.id + ".TextGrid");
    fs::create_directories(root / "labels");
    core::LabelWriteOptions w;
    w.format = core::LabelFormat::Thesis;
    core::writeLabels(r.timeline, root / phn, w);
    w.format = core::LabelFormat::TextGridLong;
    core::writeLabels(r.timeline, root / tg, w);
    // Compare with word alignments that came with the recording.
    fs::path given = s.labels;
    if (given.empty() || given.extension() != ".align") given = fs::path("labels") / (s.id + ".align");
    if (fs::exists(root / given)) {
      core::LabelTimeline ref = core::readLabels(root / given);
      std::vector<core::LabelInterval> refWords;
      for (const auto& iv : ref.words()->intervals)
        if (!core::isSilenceLabel(iv.text)) refWords.push_back(iv);
      const auto& hyp = r.timeline.words()->intervals;
      if (refWords.size() == hyp.size()) {
        std::lock_guard<std::mutex> lock(statsMutex);
        for (size_t i = 0; i < hyp.size(); ++i) {
          wordErrors.push_back(std::abs((hyp[i].range.begin - refWords[i].range.begin).count()));
          wordErrors.push_back(std::abs((hyp[i].range.end - refWords[i].range.end).count()));
        }
      }
    }
    s.labels = phn;
    return core::StepOutcome::success(std::to_string(r.timeline.phones()->intervals.size()) + " phones");
  };
  core::BatchOptions bo;
  bo.jobs = a.jobs;
  bo.redoDone = a.redo;
  core::BatchReport report;
  {
    ConsoleProgress progress;
    report = core::runBatch(session, "label", work, bo, progress, printBatchFailure);
  }
  std::printf("%s\n", report.summary().c_str());
  if (!wordErrors.empty()) {
    std::sort(wordErrors.begin(), wordErrors.end());
    double mean = 0;
    for (double e : wordErrors) mean += e;
    mean /= wordErrors.size();
    std::printf("word boundaries against the recording's own alignment: %zu, mean %.1f ms, 90th percentile %.1f ms\n",
                wordErrors.size(), 1000 * mean, 1000 * wordErrors[wordErrors.size() * 9 / 10]);
  }
  return report.failed > 0 ? 1 : 0;
}

}  // namespace

void addLabelSessionCommand(CLI::App& session, CommandRun& run) {
  auto a = std::make_shared<LabelArgs>();
  CLI::App* l = session.add_subcommand("label", "Align every sentence of a session (phones, syllables, words)");
  l->add_option("SESSION", a->session, "session folder")->required();
  l->add_option("--jobs", a->jobs, "parallel jobs (default: one per core)")->check(CLI::Range(0, 256));
  l->add_flag("--redo", a->redo, "align sentences labelled before again");
  l->callback([a, &run] { run = [a] { return runLabel(*a); }; });
}

}  // namespace thead::app
