#pragma once
// A video frame with the analysis drawn over it: feature points (with their names) and contours
// (polylines, e.g. a mask's inner and outer contours), zoomed with the wheel or setZoom and
// panned by dragging. Coordinates of overlays are image pixels (OpenCV's: pixel centres at
// integers), so they line up with what the analysis measured at any zoom.

#include <QImage>
#include <QPointF>
#include <QString>
#include <QWidget>
#include <vector>

namespace thead::widgets {

struct OverlayPoint {
  QString name;
  QPointF at;  ///< image pixels
};

struct OverlayContour {
  std::vector<QPointF> points;  ///< image pixels
  bool closed = true;
  QColor colour{255, 200, 0};
};

class FrameView : public QWidget {
  Q_OBJECT
 public:
  explicit FrameView(QWidget* parent = nullptr);

  /// Shows a frame; the zoom and pan are kept when the size is the same, otherwise fitted.
  void setImage(const QImage& image);
  const QImage& image() const { return image_; }
  void setPoints(std::vector<OverlayPoint> points);
  void setContours(std::vector<OverlayContour> contours);
  void setShowNames(bool show);

  /// Zoom (widget pixels per image pixel) about a widget position.
  void setZoom(double zoom, QPointF about);
  double zoom() const { return zoom_; }
  /// Fits the whole image into the widget (and keeps it fitted as the widget resizes, until
  /// the user zooms or pans).
  void fit();

  QPointF imageToWidget(QPointF image) const;
  QPointF widgetToImage(QPointF widget) const;
  QSize sizeHint() const override { return {640, 480}; }

 signals:
  /// A click at an image position (pixels), e.g. to mark a feature point.
  void imageClicked(QPointF image);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  QImage image_;
  std::vector<OverlayPoint> points_;
  std::vector<OverlayContour> contours_;
  bool showNames_ = true;
  double zoom_ = 1;
  QPointF offset_{0, 0};  // widget position of the image's top-left corner (pixel 0's outer edge)
  QPointF dragFrom_;
  bool dragging_ = false, moved_ = false, fitted_ = false;
  bool autoFit_ = true;  // fitted, and refitted on resize, until the user zooms or pans
};

}  // namespace thead::widgets
