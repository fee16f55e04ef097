#pragma once
// Progress on the terminal: a one-line bar on stderr, redrawn at most ten times a second;
// silent when stderr is not a terminal (CI logs, pipes).

#include <chrono>
#include <string>

#include "thead/base/Progress.h"
#include "thead/session/BatchRunner.h"

namespace thead::app {

/// Reports a batch failure as one line on stderr (clearing the progress line), serialized
/// across the batch's threads: the onFailure of runBatch and the facades built on it.
void printBatchFailure(const core::BatchFailure& failure);

class ConsoleProgress final : public core::ProgressSink {
 public:
  ConsoleProgress();
  ~ConsoleProgress() override;
  void report(double fraction, std::string_view stage) override;

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace thead::app
