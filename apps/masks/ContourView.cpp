#include "ContourView.h"

#include <QMouseEvent>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace thead::app {

namespace {

constexpr double kScaleStep = 1.04;  // Ctrl+wheel: the contour grows or shrinks 4% a notch
const QColor kColours[2] = {QColor(255, 210, 0), QColor(0, 200, 255)};  // inner, outer

double distanceToSegment(QPointF p, QPointF a, QPointF b) {
  const QPointF ab = b - a;
  const double len2 = QPointF::dotProduct(ab, ab);
  const double t = len2 > 0 ? std::clamp(QPointF::dotProduct(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  const QPointF d = p - (a + t * ab);
  return std::hypot(d.x(), d.y());
}

}  // namespace

ContourView::ContourView(QWidget* parent) : FrameView(parent) { setShowNames(false); }

void ContourView::setEditable(std::array<std::vector<QPointF>, 2> points, std::array<std::vector<QPointF>, 2> curves,
                              int stepsPerSpan) {
  contours_ = std::move(points), curves_ = std::move(curves), steps_ = std::max(1, stepsPerSpan);
  for (int k = 0; k < 2; ++k)
    if (curves_[k].size() != contours_[k].size() * static_cast<size_t>(steps_)) curves_[k] = contours_[k], steps_ = 1;
  redraw();
}

void ContourView::redraw() {
  std::vector<widgets::OverlayContour> c;
  std::vector<widgets::OverlayPoint> p;
  for (int k = 0; k < 2; ++k) {
    c.push_back({curves_[k], true, kColours[k]});
    for (const auto& q : contours_[k]) p.push_back({QString(), q});
  }
  setContours(std::move(c));
  setPoints(std::move(p));
}

std::pair<int, int> ContourView::pointAt(QPointF widget) const {
  std::pair<int, int> best{-1, -1};
  double bestD = kGrabPx;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < static_cast<int>(contours_[k].size()); ++i) {
      const QPointF d = imageToWidget(contours_[k][i]) - widget;
      if (const double dist = std::hypot(d.x(), d.y()); dist <= bestD) bestD = dist, best = {k, i};
    }
  return best;
}

std::pair<int, int> ContourView::edgeAt(QPointF widget) const {
  std::pair<int, int> best{-1, -1};
  double bestD = kGrabPx;
  for (int k = 0; k < 2; ++k) {
    const auto& c = curves_[k];
    for (int i = 0; i < static_cast<int>(c.size()); ++i) {
      const double d = distanceToSegment(widget, imageToWidget(c[i]), imageToWidget(c[(i + 1) % c.size()]));
      if (d <= bestD) bestD = d, best = {k, i / steps_};
    }
  }
  return best;
}

int ContourView::nearestContour(QPointF widget) const {
  int best = 0;
  double bestD = 1e300;
  for (int k = 0; k < 2; ++k) {
    const auto& c = curves_[k];
    for (int i = 0; i < static_cast<int>(c.size()); ++i) {
      const double d = distanceToSegment(widget, imageToWidget(c[i]), imageToWidget(c[(i + 1) % c.size()]));
      if (d < bestD) bestD = d, best = k;
    }
  }
  return best;
}

void ContourView::mousePressEvent(QMouseEvent* e) {
  const QPointF at = e->position();
  if (e->button() == Qt::RightButton) {
    if (const auto [k, i] = pointAt(at); k >= 0) emit pointRemoved(k, i);
    return;
  }
  if (e->button() == Qt::LeftButton) {
    if (e->modifiers() & Qt::ShiftModifier) {
      drag_ = Drag::Contour, dragContour_ = nearestContour(at), dragStart_ = widgetToImage(at);
      return;
    }
    if (const auto [k, i] = pointAt(at); k >= 0) {
      drag_ = Drag::Point, dragContour_ = k, dragIndex_ = i, dragStart_ = widgetToImage(at);
      return;
    }
  }
  FrameView::mousePressEvent(e);
}

void ContourView::mouseMoveEvent(QMouseEvent* e) {
  const QPointF to = widgetToImage(e->position());
  if (drag_ == Drag::Point) {
    emit pointMoved(dragContour_, dragIndex_, to, false);
  } else if (drag_ == Drag::Contour) {
    emit contourMoved(dragContour_, to - dragStart_, false);
  } else {
    FrameView::mouseMoveEvent(e);
  }
}

void ContourView::mouseReleaseEvent(QMouseEvent* e) {
  const QPointF to = widgetToImage(e->position());
  const Drag was = drag_;
  drag_ = Drag::None;
  if (was == Drag::Point) {
    emit pointMoved(dragContour_, dragIndex_, to, true);
  } else if (was == Drag::Contour) {
    emit contourMoved(dragContour_, to - dragStart_, true);
  } else {
    FrameView::mouseReleaseEvent(e);
  }
}

void ContourView::mouseDoubleClickEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton) return;
  if (pointAt(e->position()).first >= 0) return;  // on a point: nothing to add
  if (const auto [k, i] = edgeAt(e->position()); k >= 0) emit pointInserted(k, i, widgetToImage(e->position()));
}

void ContourView::wheelEvent(QWheelEvent* e) {
  if (e->modifiers() & Qt::ControlModifier) {
    const int notches = e->angleDelta().y() / 120;
    if (notches != 0) emit contourScaled(nearestContour(e->position()), std::pow(kScaleStep, notches));
    return;
  }
  FrameView::wheelEvent(e);
}

}  // namespace thead::app
