#pragma once
// The one runner every batch step over a session uses (import, labelling, analysis, model
// building): sentences processed by parallel jobs, progress reported, each outcome saved in
// the manifest as soon as it is known so a killed run resumes where it stopped (finished
// sentences are not redone), and failures reported one line each and summarized.

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/session/Session.h"

namespace thead::core {

/// What one sentence's work came to. Work may also throw thead::core::Error: that is a failure
/// with the error's message.
struct StepOutcome {
  bool ok = true;
  std::string message;
  static StepOutcome success(std::string note = {}) { return {true, std::move(note)}; }
  static StepOutcome failure(std::string why) { return {false, std::move(why)}; }
};

/// The work of a step on one sentence. It gets a copy of the sentence to fill in (frame
/// count, labels path, ...); on success the copy replaces the session's. Called from several
/// threads at once: it must not touch the Session.
using SentenceWork = std::function<StepOutcome(Sentence& sentence)>;

struct BatchOptions {
  int jobs = 0;             ///< parallel jobs; 0 = one per core
  bool redoDone = false;    ///< also redo sentences already done
  bool retryFailed = true;  ///< redo sentences that failed last time
  /// Only these sentences (empty: all).
  std::vector<std::string> only;

  bool isValid(std::string* why = nullptr) const;
};

struct BatchFailure {
  std::string id;
  std::string message;
};

struct BatchReport {
  std::string step;
  int total = 0;    ///< sentences in scope
  int done = 0;     ///< done in this run
  int skipped = 0;  ///< already done before (not redone)
  int failed = 0;
  std::vector<BatchFailure> failures;
  bool cancelled = false;
  std::chrono::duration<double> elapsed{0.0};

  /// "import: 398 done, 0 skipped, 2 failed of 400 in 12.3 s".
  std::string summary() const;
};

/// Runs a step over a session's sentences. onFailure, if set, is called (serialized) as each
/// failure happens, for one-line reports.
BatchReport runBatch(Session& session, const std::string& step, const SentenceWork& work, const BatchOptions& options,
                     ProgressSink& progress, const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
