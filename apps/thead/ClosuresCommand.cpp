// thead closures MODEL [--suggest] [--apply-above C]: every m, b, p of a model's labels against
// the recorded lip opening, the least confident first, with suggested corrections; applying
// them is one transaction with its history entry (thead db undo takes it back).
#include <cmath>
#include <cstdio>
#include <set>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/database/ClosureReview.h"

namespace thead::app {
namespace {

struct ClosuresArgs {
  std::string model, sentence, phoneme;
  bool suggest = false;
  double applyAbove = -1;
  int limit = 20;
  core::ClosureReviewOptions options;
};

int runClosures(const ClosuresArgs& a) {
  core::ModelDatabase db = core::ModelDatabase::open(a.model);
  std::vector<core::ClosureReview> all = core::reviewClosures(db, a.options);
  std::vector<core::ClosureReview> list;
  for (const auto& r : all) {
    if (!a.sentence.empty() && r.sentence != a.sentence) continue;
    if (!a.phoneme.empty() && std::string(core::phonemeName(r.phoneme)) != a.phoneme) continue;
    list.push_back(r);
  }
  int closed = 0, suggestions = 0, unmeasured = 0;
  for (const auto& r : list) closed += r.confidence >= 1, suggestions += r.hasSuggestion(), unmeasured += !r.measured();
  std::printf(
      "%zu closures (m, b, p): %d closed within their labels, %zu left to check, %d with a suggested correction, %d "
      "without measured frames\n",
      list.size(), closed, list.size() - closed - unmeasured, suggestions, unmeasured);
  std::printf("%-8s %4s %-3s %15s %8s %5s", "sentence", "seg", "ph", "labelled (s)", "min mm", "conf");
  if (a.suggest) std::printf(" %15s %5s", "suggested (s)", "conf");
  std::printf("\n");
  int shown = 0;
  for (const auto& r : list) {
    if (a.limit > 0 && shown >= a.limit) break;
    if (!r.measured() || r.confidence >= 1) break;
    ++shown;
    std::printf("%-8s %4d %-3s %7.3f-%7.3f %8.2f %5.2f", r.sentence.c_str(), r.index,
                std::string(core::phonemeName(r.phoneme)).c_str(), r.labelled.begin.count(), r.labelled.end.count(),
                r.minOpeningMm, r.confidence);
    if (a.suggest && r.hasSuggestion())
      std::printf(" %7.3f-%7.3f %5.2f", r.suggested->begin.count(), r.suggested->end.count(), r.suggestedConfidence);
    std::printf("\n");
  }
  if (a.applyAbove >= 0) {
    // The closures the technician rejected in the closure corrector stay as labelled.
    const std::set<core::ClosureKey> rejected = core::readClosureRejections(db.dir());
    int skipped = 0;
    const core::ClosureCorrectionResult c =
        core::applyClosureSuggestions(db, list, a.applyAbove, [&](const core::ClosureReview& r) {
          const bool no = rejected.count(core::keyOf(r)) > 0;
          skipped += no;  // asked only of the suggestions that would be applied
          return no;
        });
    if (skipped)
      std::printf("%d closure%s rejected in the closure corrector left as labelled (%s)\n", skipped,
                  skipped == 1 ? "" : "s", core::kClosureRejectionsFile);
    if (!c.edit) {
      std::printf("no suggestion reaches confidence %.2f: nothing changed\n", a.applyAbove);
      return 0;
    }
    int left = 0;
    for (const auto& r : core::reviewClosures(db, a.options)) left += r.measured() && r.confidence < 1;
    std::printf(
        "%s: %zu boundaries moved (history entry %lld; thead db undo takes it back); %d closures left to check\n",
        c.description.c_str(), c.boundaries, static_cast<long long>(c.edit->historyId), left);
  }
  return 0;
}

}  // namespace

void addClosuresCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<ClosuresArgs>();
  CLI::App* c = app.add_subcommand(
      "closures",
      "Check every m, b, p against the recorded lips (least confident first), suggest and apply corrections");
  c->add_option("MODEL", a->model, "model folder")->required();
  c->add_flag("--suggest", a->suggest,
              "show the suggested corrections (the closure moved onto the frames where the lips are closed)");
  c->add_option("--apply-above", a->applyAbove,
                "apply every suggestion whose confidence reaches C (0..1), as one undoable edit; closures rejected in "
                "the closure corrector (MODEL/closure-review.json) stay as labelled")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--sentence", a->sentence, "only this sentence");
  c->add_option("--phoneme", a->phoneme, "only this phoneme (m, b or p)");
  c->add_option("--limit", a->limit, "rows to list (default 20; 0: all)");
  c->add_option("--closed-mm", a->options.closedMm, "an opening at most this is closed lips (default 1 mm)");
  c->add_option("--search", a->options.searchSeconds, "how far a suggestion may move a boundary (default 0.15 s)");
  c->callback([a, &run] { run = [a] { return runClosures(*a); }; });
}

}  // namespace thead::app
