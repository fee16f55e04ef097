#include "thead/widgets/FrameView.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace thead::widgets {

FrameView::FrameView(QWidget* parent) : QWidget(parent) { setMouseTracking(false); }

void FrameView::setImage(const QImage& image) {
  const bool same = image.size() == image_.size();
  image_ = image;
  if (!same || !fitted_) fit();
  update();
}

void FrameView::setPoints(std::vector<OverlayPoint> points) {
  points_ = std::move(points);
  update();
}

void FrameView::setContours(std::vector<OverlayContour> contours) {
  contours_ = std::move(contours);
  update();
}

void FrameView::setShowNames(bool show) {
  showNames_ = show;
  update();
}

void FrameView::fit() {
  if (image_.isNull() || width() <= 0 || height() <= 0) return;
  zoom_ = std::min(static_cast<double>(width()) / image_.width(), static_cast<double>(height()) / image_.height());
  offset_ = QPointF((width() - zoom_ * image_.width()) / 2, (height() - zoom_ * image_.height()) / 2);
  fitted_ = true;
  autoFit_ = true;
  update();
}

void FrameView::setZoom(double zoom, QPointF about) {
  zoom = std::clamp(zoom, 0.05, 64.0);
  autoFit_ = false;
  const QPointF img = widgetToImage(about);
  zoom_ = zoom;
  // Keep the image point under `about` where it was.
  offset_ = about - QPointF((img.x() + 0.5) * zoom_, (img.y() + 0.5) * zoom_);
  update();
}

// Pixel centre i of the image sits at widget offset + (i + 0.5) * zoom.
QPointF FrameView::imageToWidget(QPointF p) const {
  return offset_ + QPointF((p.x() + 0.5) * zoom_, (p.y() + 0.5) * zoom_);
}
QPointF FrameView::widgetToImage(QPointF w) const {
  return QPointF((w.x() - offset_.x()) / zoom_ - 0.5, (w.y() - offset_.y()) / zoom_ - 0.5);
}

void FrameView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(40, 40, 40));
  if (!image_.isNull()) {
    p.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 2);
    p.drawImage(QRectF(offset_, QSizeF(image_.width() * zoom_, image_.height() * zoom_)), image_);
  }
  p.setRenderHint(QPainter::Antialiasing);
  for (const auto& c : contours_) {
    if (c.points.size() < 2) continue;
    std::vector<QPointF> w;
    for (const auto& q : c.points) w.push_back(imageToWidget(q));
    p.setPen(QPen(c.colour, 1.5));
    if (c.closed)
      p.drawPolygon(w.data(), static_cast<int>(w.size()));
    else
      p.drawPolyline(w.data(), static_cast<int>(w.size()));
  }
  for (const auto& pt : points_) {
    const QPointF w = imageToWidget(pt.at);
    p.setPen(QPen(QColor(0, 255, 0), 1.5));
    p.drawLine(w - QPointF(4, 0), w + QPointF(4, 0));
    p.drawLine(w - QPointF(0, 4), w + QPointF(0, 4));
    if (showNames_) p.drawText(w + QPointF(5, -5), pt.name);
  }
}

void FrameView::wheelEvent(QWheelEvent* e) {
  const double steps = e->angleDelta().y() / 120.0;
  setZoom(zoom_ * std::pow(1.25, steps), e->position());
  e->accept();
}

void FrameView::mousePressEvent(QMouseEvent* e) {
  dragging_ = true, moved_ = false;
  dragFrom_ = e->position();
}

void FrameView::mouseMoveEvent(QMouseEvent* e) {
  if (!dragging_) return;
  const QPointF d = e->position() - dragFrom_;
  if (std::abs(d.x()) + std::abs(d.y()) > 2) moved_ = true;
  if (moved_) {
    autoFit_ = false;
    offset_ += d;
    dragFrom_ = e->position();
    update();
  }
}

void FrameView::mouseReleaseEvent(QMouseEvent* e) {
  if (dragging_ && !moved_) emit imageClicked(widgetToImage(e->position()));
  dragging_ = false;
}

void FrameView::resizeEvent(QResizeEvent*) {
  // Until the user zooms or pans, the image stays fitted to the widget.
  if (!image_.isNull() && (!fitted_ || autoFit_)) fit();
}

}  // namespace thead::widgets
