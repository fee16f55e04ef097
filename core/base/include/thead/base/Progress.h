#pragma once
// Progress and cancellation for long work, with no UI in it. A workflow facade takes a
// ProgressSink&; the apps adapt it to Qt signals and progress bars, the CLI to a text line.

#include <atomic>
#include <string>
#include <string_view>

namespace thead::core {

/// Receives progress reports from long work and tells it whether to stop.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  /// fraction in [0, 1] of the whole job; stage names what is being done ("reading word list").
  virtual void report(double fraction, std::string_view stage) = 0;
  /// Polled by the work between items; when true the work stops and returns what it has,
  /// marked as cancelled in its result.
  virtual bool cancelRequested() const { return false; }
};

/// A sink that ignores reports and never cancels.
class NullProgress final : public ProgressSink {
 public:
  void report(double, std::string_view) override {}
};

/// A sink that can be cancelled from another thread (e.g. a Cancel button). Ignores reports;
/// derive and override report() to show them.
class CancellableProgress : public ProgressSink {
 public:
  void report(double, std::string_view) override {}
  void cancel() { cancelled_.store(true); }
  bool cancelRequested() const override { return cancelled_.load(); }

 private:
  std::atomic<bool> cancelled_{false};
};

/// Maps the progress of one step of a job onto a sub-range [begin, end] of its parent's range.
class SubProgress final : public ProgressSink {
 public:
  SubProgress(ProgressSink& parent, double begin, double end) : parent_(parent), begin_(begin), end_(end) {}
  void report(double fraction, std::string_view stage) override;
  bool cancelRequested() const override { return parent_.cancelRequested(); }

 private:
  ProgressSink& parent_;
  double begin_;
  double end_;
};

}  // namespace thead::core
