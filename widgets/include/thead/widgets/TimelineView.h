#pragma once
// A view of a label timeline: one row per tier, intervals as boxes with their labels, points
// as ticks, a cursor line at the current time. It draws a timeline it does not own. When
// editable, a boundary can be dragged (the mouse within kGrabPx of it) and a label retyped
// (double-click, Enter to keep, Escape to drop); the view does not change its timeline but
// reports the edit, which its owner applies (core::moveBoundary / relabel, with undo) and
// shows with updateTimeline().

#include <QWidget>
#include <optional>

#include "thead/labels/LabelTimeline.h"

class QLineEdit;

namespace thead::widgets {

class TimelineView : public QWidget {
  Q_OBJECT
 public:
  explicit TimelineView(QWidget* parent = nullptr);

  /// Shows this timeline (copied). The visible range becomes its whole extent.
  void setTimeline(const core::LabelTimeline& timeline);
  /// Shows an edited version of the timeline, keeping the visible range.
  void updateTimeline(const core::LabelTimeline& timeline);
  const core::LabelTimeline& timeline() const { return timeline_; }
  /// The time range shown across the widget's width.
  void setVisibleRange(core::TimeRange range);
  core::TimeRange visibleRange() const { return visible_; }
  /// Moves the cursor (a vertical line) to a time.
  void setCursor(core::Seconds t);
  core::Seconds cursor() const { return cursor_; }
  /// Lets the user drag boundaries and retype labels (off by default).
  void setEditable(bool editable) { editable_ = editable; }
  bool editable() const { return editable_; }
  /// Dragged boundaries snap to multiples of this (e.g. the video's frame period); 0: no snap.
  void setSnap(core::Seconds step) { snap_ = step; }

  /// Height of one tier row, in pixels.
  static constexpr int kRowHeight = 28;
  /// How near (pixels) the mouse must be to a boundary to drag it.
  static constexpr int kGrabPx = 4;
  QSize sizeHint() const override;
  /// Widget x of a time.
  double xOf(core::Seconds t) const;

 signals:
  /// Emitted when the user clicks: the time under the mouse.
  void timeClicked(double seconds);
  /// The user dragged the boundary at `from` of a tier to `to` (seconds).
  void boundaryDragged(const QString& tier, double from, double to);
  /// The user retyped the label of interval `index` of a tier.
  void labelEdited(const QString& tier, int index, const QString& text);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  core::Seconds timeAt(double x) const;
  /// The boundary of an interval tier under a widget position, if any.
  std::optional<std::pair<int, core::Seconds>> boundaryAt(QPointF pos) const;

  core::LabelTimeline timeline_;
  core::TimeRange visible_{core::Seconds(0.0), core::Seconds(1.0)};
  core::Seconds cursor_{0.0};
  bool editable_ = false;
  core::Seconds snap_{0.0};
  struct Drag {
    int row = 0;
    core::Seconds from{0.0}, to{0.0};
  };
  std::optional<Drag> drag_;
  QLineEdit* editor_ = nullptr;
};

}  // namespace thead::widgets
