#pragma once
// The audio around the current time (thesis Fig. 2.16: a frame's audio context): the waveform
// as its min/max envelope per pixel column over a context of +-context() seconds about the
// cursor, which follows the cursor. The wheel widens or narrows the context (reported, so that
// the other views of the same time can follow), a drag selects a stretch (e.g. to play it).

#include <QWidget>
#include <optional>
#include <vector>

#include "thead/base/Time.h"

namespace thead::widgets {

class WaveformView : public QWidget {
  Q_OBJECT
 public:
  explicit WaveformView(QWidget* parent = nullptr);

  /// Mono samples in [-1, 1] at a rate in Hz (copied).
  void setAudio(std::vector<float> mono, int sampleRate);
  const std::vector<float>& samples() const { return samples_; }
  int sampleRate() const { return rate_; }
  core::Seconds duration() const;

  /// Half the width of the window shown about the cursor (clamped to 10 ms .. 30 s).
  void setContext(core::Seconds halfWidth);
  core::Seconds context() const { return context_; }
  /// Moves the cursor; the shown window follows it.
  void setCursor(core::Seconds t);
  core::Seconds cursor() const { return cursor_; }
  /// The time range across the widget: cursor +- context.
  core::TimeRange visibleRange() const;
  /// A highlighted stretch (nullopt: none).
  void setSelection(std::optional<core::TimeRange> selection);
  std::optional<core::TimeRange> selection() const { return selection_; }

  /// Widget x of a time, and the time at a widget x.
  double xOf(core::Seconds t) const;
  core::Seconds timeAt(double x) const;
  QSize sizeHint() const override { return {600, 120}; }

 signals:
  void timeClicked(double seconds);
  /// The context changed (wheel or setContext): the new visible range.
  void visibleRangeChanged(double begin, double end);
  void selectionChanged(double begin, double end);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;

 private:
  std::vector<float> samples_;
  int rate_ = 16000;
  core::Seconds context_{0.5};
  core::Seconds cursor_{0.0};
  std::optional<core::TimeRange> selection_;
  std::optional<core::Seconds> pressAt_;
  bool selecting_ = false;
};

}  // namespace thead::widgets
