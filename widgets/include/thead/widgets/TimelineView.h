#pragma once
// A view of a label timeline: one row per tier, intervals as boxes with their labels, points
// as ticks, a cursor line at the current time. It draws a timeline it does not own.

#include <QWidget>

#include "thead/labels/LabelTimeline.h"

namespace thead::widgets {

class TimelineView : public QWidget {
  Q_OBJECT
 public:
  explicit TimelineView(QWidget* parent = nullptr);

  /// Shows this timeline (copied). The visible range becomes its whole extent.
  void setTimeline(const core::LabelTimeline& timeline);
  const core::LabelTimeline& timeline() const { return timeline_; }
  /// The time range shown across the widget's width.
  void setVisibleRange(core::TimeRange range);
  core::TimeRange visibleRange() const { return visible_; }
  /// Moves the cursor (a vertical line) to a time.
  void setCursor(core::Seconds t);
  core::Seconds cursor() const { return cursor_; }

  /// Height of one tier row, in pixels.
  static constexpr int kRowHeight = 28;
  QSize sizeHint() const override;

 signals:
  /// Emitted when the user clicks: the time under the mouse.
  void timeClicked(double seconds);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;

 private:
  double xOf(core::Seconds t) const;
  core::Seconds timeAt(double x) const;

  core::LabelTimeline timeline_;
  core::TimeRange visible_{core::Seconds(0.0), core::Seconds(1.0)};
  core::Seconds cursor_{0.0};
};

}  // namespace thead::widgets
