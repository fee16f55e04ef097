#include "thead/session/BatchRunner.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <mutex>

#include "thead/base/Error.h"
#include "thead/base/Parallel.h"

namespace thead::core {

bool BatchOptions::isValid(std::string* why) const {
  if (jobs < 0 || jobs > 256) {
    if (why) *why = "jobs must be between 0 (one per core) and 256";
    return false;
  }
  return true;
}

std::string BatchReport::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %d done, %d skipped (done before), %d failed of %d in %.1f s%s", step.c_str(),
                done, skipped, failed, total, elapsed.count(), cancelled ? " (cancelled)" : "");
  return buf;
}

BatchReport runBatch(Session& session, const std::string& step, const SentenceWork& work, const BatchOptions& options,
                     ProgressSink& progress, const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  THEAD_ASSERT(options.isValid(&why), why.c_str());
  auto t0 = std::chrono::steady_clock::now();
  BatchReport report;
  report.step = step;

  std::vector<Sentence> todo;
  for (const auto& s : session.sentences()) {
    if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), s.id) == options.only.end())
      continue;
    ++report.total;
    const StepState* st = s.step(step);
    bool isDone = st && st->status == StepStatus::Done;
    bool isFailed = st && st->status == StepStatus::Failed;
    if ((isDone && !options.redoDone) || (isFailed && !options.retryFailed)) {
      ++report.skipped;
      continue;
    }
    todo.push_back(s);
  }

  std::mutex mutex;
  std::atomic<bool> stop{false};
  size_t finished = 0;
  std::exception_ptr saveError;
  auto finish = [&](Sentence& s, const StepOutcome& outcome) {
    std::lock_guard<std::mutex> lock(mutex);
    if (outcome.ok) {
      if (Sentence* live = session.find(s.id)) {
        auto steps = live->steps;
        *live = s;
        live->steps = steps;
      }
      session.setStep(s.id, step, StepStatus::Done, outcome.message);
      ++report.done;
    } else {
      session.setStep(s.id, step, StepStatus::Failed, outcome.message);
      ++report.failed;
      report.failures.push_back({s.id, outcome.message});
      if (onFailure) onFailure(report.failures.back());
    }
    try {
      session.save();  // each outcome is kept at once: a killed run resumes from here
    } catch (...) {
      if (!saveError) saveError = std::current_exception();
      stop = true;
    }
    ++finished;
    progress.report(todo.empty() ? 1.0 : static_cast<double>(finished) / todo.size(), step + " " + s.id);
  };
  auto one = [&](size_t i) {
    Sentence s = todo[i];
    StepOutcome outcome;
    try {
      outcome = work(s);
    } catch (const Error& e) {
      outcome = StepOutcome::failure(e.what());
    } catch (const std::exception& e) {
      outcome = StepOutcome::failure(std::string("internal error: ") + e.what());
    }
    finish(s, outcome);
  };
  auto stopNow = [&] {
    if (progress.cancelRequested()) stop = true;
    return stop.load();
  };
  const size_t taken = parallelFor(todo.size(), options.jobs, one, stopNow);
  if (saveError) std::rethrow_exception(saveError);
  report.cancelled = stop && taken < todo.size();
  report.elapsed = std::chrono::steady_clock::now() - t0;
  return report;
}

}  // namespace thead::core
