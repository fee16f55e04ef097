#pragma once
// A 3D view of meshes and points (a scan, a head model) for the scan fitter: orbit with the left
// button, pan with the right or middle one, zoom with the wheel; a left click that does not move
// picks the pickable point under the mouse; markers (landmarks) drawn over the picture and
// dragged. Drawn by the project's renderer (OpenGL through EGL, or its CPU rasterizer), shaded,
// as a wireframe, or as points. Two views are linked by forwarding orbited() to orbitBy().

#include <QImage>
#include <QWidget>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <opencv2/core.hpp>

#include "thead/render/Renderer.h"

namespace thead::app {

class SceneView : public QWidget {
  Q_OBJECT
 public:
  enum class Style { Shaded, Wireframe, Points };
  /// Something drawn: a mesh with its texture (8-bit BGR, or BGRA when blended).
  struct Layer {
    core::RenderMesh mesh;
    cv::Mat texture;
    bool lit = true;
    bool blend = false;
  };
  struct Marker {
    std::string name;
    glm::dvec3 position{0.0};  ///< the view's object frame, mm
    QColor colour;
    bool hollow = false;  ///< a proposal, not yet placed
    bool selected = false;
  };

  explicit SceneView(QWidget* parent = nullptr);
  ~SceneView() override;

  void setLayers(std::vector<Layer> layers);
  void setMarkers(std::vector<Marker> markers);
  const std::vector<Marker>& markers() const { return markers_; }
  /// Points a click can pick (the scan's), object frame; null: nothing to pick.
  void setPickPoints(const std::vector<glm::vec3>* points) { pickPoints_ = points; }
  void setStyle(Style s);
  Style style() const { return style_; }
  /// What is looked at: the centre and radius (mm) of the object, and the rotation taking the
  /// object's frame to the head frame (x left, y up, z out of the face) so that the view starts
  /// from the front of the face.
  void frame(const glm::dvec3& centre, double radiusMm, const glm::dmat3& objectToHead = glm::dmat3(1.0));

  /// Where an object point shows (widget pixels); nullopt behind the camera.
  std::optional<QPointF> project(const glm::dvec3& p) const;
  /// The front-most pickable point within a few pixels of pos: its index.
  std::optional<size_t> pick(const QPoint& pos) const;
  /// The last picture drawn.
  const QImage& picture() const { return picture_; }
  /// A short description of the renderer ("opengl: llvmpipe ...", "cpu").
  std::string rendererName() const;

 public slots:
  /// Turns the view by yaw and pitch (degrees) and zooms by factor (> 1: closer).
  void orbitBy(double yawDeg, double pitchDeg, double zoom);

 signals:
  /// A click (no drag) on a pickable point.
  void picked(size_t pointIndex);
  /// A marker dragged onto a pickable point.
  void markerMoved(int marker, size_t pointIndex);
  /// The user turned or zoomed this view (for the linked one).
  void orbited(double yawDeg, double pitchDeg, double zoom);

 protected:
  void paintEvent(QPaintEvent*) override;
  void resizeEvent(QResizeEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  glm::dmat4 objectToCamera() const;
  core::CameraIntrinsics camera() const;
  void render();
  int markerAt(const QPoint& pos) const;

  std::vector<Layer> layers_;
  std::vector<Marker> markers_;
  const std::vector<glm::vec3>* pickPoints_ = nullptr;
  Style style_ = Style::Shaded;
  glm::dvec3 centre_{0.0};
  glm::dmat3 objectToHead_{1.0};
  double radius_ = 100, distance_ = 600, yaw_ = 0, pitch_ = 0;
  glm::dvec2 pan_{0.0};
  std::unique_ptr<core::Renderer> renderer_;
  QImage picture_;
  bool dirty_ = true;
  QPoint pressAt_, lastAt_;
  bool dragging_ = false;
  int draggedMarker_ = -1;
  Qt::MouseButton button_ = Qt::NoButton;
};

}  // namespace thead::app
