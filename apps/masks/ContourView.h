#pragma once
// A frame view whose two closed contours are edited with the mouse: drag a point; Shift+drag
// moves the whole contour nearest the press; double-click on a curve adds a point there;
// right-click on a point deletes it; Ctrl+wheel scales the contour under the cursor. Anywhere
// else the view pans and zooms as FrameView does. Coordinates are image pixels; the window
// turns them into the part's millimetres. Contour 0 is the inner one, 1 the outer.

#include <array>
#include <vector>

#include "thead/widgets/FrameView.h"

namespace thead::app {

class ContourView : public widgets::FrameView {
  Q_OBJECT
 public:
  explicit ContourView(QWidget* parent = nullptr);

  /// The two contours' points (image pixels) to edit and the curves they stand for, drawn:
  /// curves[k] holds stepsPerSpan samples from each point to the next (1: the polygon itself).
  void setEditable(std::array<std::vector<QPointF>, 2> points, std::array<std::vector<QPointF>, 2> curves,
                   int stepsPerSpan);
  const std::array<std::vector<QPointF>, 2>& editable() const { return contours_; }
  /// Widget pixels within which a press takes a point or an edge.
  static constexpr double kGrabPx = 7;

 signals:
  /// A point dragged to `to` (while dragging: final = false; on release: final = true).
  void pointMoved(int contour, int index, QPointF to, bool final);
  void contourMoved(int contour, QPointF by, bool final);
  void pointInserted(int contour, int afterIndex, QPointF at);
  void pointRemoved(int contour, int index);
  void contourScaled(int contour, double factor);

 protected:
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  /// The point within kGrabPx of a widget position ({-1, -1}: none).
  std::pair<int, int> pointAt(QPointF widget) const;
  /// The span of a curve within kGrabPx ({-1, -1}: none): contour and the index of its first point.
  std::pair<int, int> edgeAt(QPointF widget) const;
  /// The contour whose points lie nearest a widget position.
  int nearestContour(QPointF widget) const;
  void redraw();

  std::array<std::vector<QPointF>, 2> contours_, curves_;
  int steps_ = 1;
  enum class Drag { None, Point, Contour } drag_ = Drag::None;
  int dragContour_ = -1, dragIndex_ = -1;
  QPointF dragStart_;  // image pixels
};

}  // namespace thead::app
