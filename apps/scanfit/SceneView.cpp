#include "SceneView.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "thead/widgets/Messages.h"

namespace thead::app {
namespace {
constexpr double kFieldOfViewDeg = 30;
constexpr int kClickSlopPx = 4;      // a press that moves less is a click
constexpr double kPickRadiusPx = 8;  // a click picks a point this close
constexpr double kFrontDepthMm = 6;  // points this far behind the front-most under the mouse are hidden
constexpr double kDegreesPerPx = 0.4;
}  // namespace

SceneView::SceneView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(320, 320);
  setMouseTracking(false);
  setFocusPolicy(Qt::ClickFocus);
}

SceneView::~SceneView() = default;

void SceneView::setLayers(std::vector<Layer> layers) {
  layers_ = std::move(layers);
  dirty_ = true;
  update();
}

void SceneView::setMarkers(std::vector<Marker> markers) {
  markers_ = std::move(markers);
  update();
}

void SceneView::setStyle(Style s) {
  style_ = s;
  dirty_ = true;
  update();
}

void SceneView::frame(const glm::dvec3& centre, double radiusMm, const glm::dmat3& objectToHead) {
  centre_ = centre;
  radius_ = std::max(radiusMm, 1.0);
  objectToHead_ = objectToHead;
  distance_ = radius_ / std::tan(kFieldOfViewDeg * M_PI / 360.0) * 1.15;
  yaw_ = pitch_ = 0;
  pan_ = glm::dvec2(0.0);
  dirty_ = true;
  update();
}

core::CameraIntrinsics SceneView::camera() const {
  return core::CameraIntrinsics::withFieldOfView(std::max(width(), 16), std::max(height(), 16), kFieldOfViewDeg);
}

glm::dmat4 SceneView::objectToCamera() const {
  // Head frame (y up, z to the viewer) to camera (x right, y down, z ahead): F = diag(1, -1, -1).
  glm::dmat4 m(1.0);
  m = glm::translate(m, glm::dvec3(pan_.x, pan_.y, distance_));
  glm::dmat4 f(1.0);
  f[1][1] = -1, f[2][2] = -1;
  m = m * f;
  m = glm::rotate(m, glm::radians(pitch_), glm::dvec3(1, 0, 0));
  m = glm::rotate(m, glm::radians(yaw_), glm::dvec3(0, 1, 0));
  m = m * glm::dmat4(objectToHead_);
  m = glm::translate(m, -centre_);
  return m;
}

std::optional<QPointF> SceneView::project(const glm::dvec3& p) const {
  glm::dvec4 c = objectToCamera() * glm::dvec4(p, 1.0);
  if (c.z <= 1e-3) return std::nullopt;
  glm::dvec2 px = camera().project(glm::dvec3(c));
  return QPointF(px.x, px.y);
}

std::optional<size_t> SceneView::pick(const QPoint& pos) const {
  if (!pickPoints_) return std::nullopt;
  const glm::dmat4 m = objectToCamera();
  const auto cam = camera();
  // The points near the mouse on the front surface (within kFrontDepthMm of the front-most one:
  // those behind it are hidden), and of those the one nearest the mouse.
  struct Near {
    size_t index;
    double px2, depth;
  };
  std::vector<Near> near;
  double front = 1e300;
  for (size_t i = 0; i < pickPoints_->size(); ++i) {
    glm::dvec4 c = m * glm::dvec4(glm::dvec3((*pickPoints_)[i]), 1.0);
    if (c.z <= 1e-3) continue;
    glm::dvec2 px = cam.project(glm::dvec3(c));
    double dx = px.x - pos.x(), dy = px.y - pos.y();
    if (dx * dx + dy * dy > kPickRadiusPx * kPickRadiusPx) continue;
    near.push_back({i, dx * dx + dy * dy, c.z});
    front = std::min(front, c.z);
  }
  std::optional<size_t> best;
  double bestPx2 = 1e300;
  for (const auto& n : near)
    if (n.depth < front + kFrontDepthMm && n.px2 < bestPx2) bestPx2 = n.px2, best = n.index;
  return best;
}

std::string SceneView::rendererName() const { return renderer_ ? renderer_->description() : "none yet"; }

void SceneView::orbitBy(double yawDeg, double pitchDeg, double zoom) {
  yaw_ += yawDeg;
  pitch_ = std::clamp(pitch_ + pitchDeg, -89.0, 89.0);
  distance_ = std::clamp(distance_ / std::max(zoom, 1e-3), radius_ * 0.3, radius_ * 40);
  dirty_ = true;
  update();
}

void SceneView::resizeEvent(QResizeEvent*) {
  renderer_.reset();
  dirty_ = true;
}

void SceneView::render() {
  const auto cam = camera();
  if (!renderer_ || renderer_->camera().width != cam.width || renderer_->camera().height != cam.height)
    renderer_ = core::makeRenderer(core::RendererKind::Auto, cam);
  renderer_->begin(cv::Scalar(48, 44, 40));
  const glm::dmat4 m = objectToCamera();
  if (style_ != Style::Points)
    for (const auto& l : layers_) {
      core::DrawCall dc;
      dc.mesh = &l.mesh;
      dc.texture = &l.texture;
      dc.modelToCamera = m;
      dc.cullBackFaces = false;
      dc.blend = l.blend;
      dc.depthWrite = !l.blend;
      if (!l.lit) dc.ambient = 0.8f, dc.diffuse = 0.25f;
      renderer_->draw(dc);
    }
  cv::Mat bgr = renderer_->finish();
  picture_ = widgets::imageFromBgr(bgr.data, bgr.cols, bgr.rows, bgr.step);
  if (style_ != Style::Shaded) {
    QPainter p(&picture_);
    p.setRenderHint(QPainter::Antialiasing, false);
    const auto camI = camera();
    for (const auto& l : layers_) {
      std::vector<QPointF> px(l.mesh.positions.size());
      std::vector<bool> ok(px.size(), false);
      for (size_t i = 0; i < px.size(); ++i) {
        glm::dvec4 c = m * glm::dvec4(glm::dvec3(l.mesh.positions[i]), 1.0);
        if (c.z <= 1e-3) continue;
        glm::dvec2 q = camI.project(glm::dvec3(c));
        px[i] = QPointF(q.x, q.y), ok[i] = true;
      }
      if (style_ == Style::Points) {
        p.setPen(QPen(QColor(225, 215, 200), 1));
        for (size_t i = 0; i < px.size(); ++i)
          if (ok[i]) p.drawPoint(px[i]);
      } else {
        p.setPen(QPen(QColor(30, 30, 30, 160), 0));
        for (const auto& t : l.mesh.triangles)
          for (int k = 0; k < 3; ++k) {
            unsigned a = t[k], b = t[(k + 1) % 3];
            if (a < b && ok[a] && ok[b]) p.drawLine(px[a], px[b]);
          }
      }
    }
  }
  dirty_ = false;
}

void SceneView::paintEvent(QPaintEvent*) {
  if (dirty_ || picture_.size() != size()) render();
  QPainter p(this);
  p.drawImage(0, 0, picture_);
  p.setRenderHint(QPainter::Antialiasing, true);
  for (const auto& mk : markers_) {
    auto at = project(mk.position);
    if (!at) continue;
    const double r = mk.selected ? 7 : 5;
    p.setPen(QPen(mk.selected ? QColor(255, 255, 255) : mk.colour.darker(150), mk.selected ? 2.5 : 1.5));
    p.setBrush(mk.hollow ? Qt::NoBrush : QBrush(mk.colour));
    p.drawEllipse(*at, r, r);
    if (mk.selected) {
      p.setPen(QColor(255, 255, 255));
      p.drawText(*at + QPointF(9, -9), QString::fromStdString(mk.name));
    }
  }
}

int SceneView::markerAt(const QPoint& pos) const {
  for (size_t i = 0; i < markers_.size(); ++i) {
    if (markers_[i].hollow) continue;
    auto at = project(markers_[i].position);
    if (at && std::hypot(at->x() - pos.x(), at->y() - pos.y()) < 8) return int(i);
  }
  return -1;
}

void SceneView::mousePressEvent(QMouseEvent* e) {
  pressAt_ = lastAt_ = e->pos();
  button_ = e->button();
  dragging_ = false;
  draggedMarker_ = e->button() == Qt::LeftButton ? markerAt(e->pos()) : -1;
}

void SceneView::mouseMoveEvent(QMouseEvent* e) {
  if (button_ == Qt::NoButton) return;
  if (!dragging_ && (e->pos() - pressAt_).manhattanLength() <= kClickSlopPx) return;
  dragging_ = true;
  const QPoint d = e->pos() - lastAt_;
  lastAt_ = e->pos();
  if (draggedMarker_ >= 0) {
    if (auto i = pick(e->pos())) emit markerMoved(draggedMarker_, *i);
    return;
  }
  if (button_ == Qt::LeftButton) {
    orbitBy(d.x() * kDegreesPerPx, d.y() * kDegreesPerPx, 1.0);
    emit orbited(d.x() * kDegreesPerPx, d.y() * kDegreesPerPx, 1.0);
  } else {
    const double mmPerPx = distance_ / camera().fx;
    pan_ += glm::dvec2(d.x(), d.y()) * mmPerPx;
    dirty_ = true;
    update();
  }
}

void SceneView::mouseReleaseEvent(QMouseEvent* e) {
  if (button_ == Qt::LeftButton && !dragging_)
    if (auto i = pick(e->pos())) emit picked(*i);
  button_ = Qt::NoButton;
  dragging_ = false;
  draggedMarker_ = -1;
}

void SceneView::wheelEvent(QWheelEvent* e) {
  const double zoom = std::pow(1.0015, e->angleDelta().y());
  orbitBy(0, 0, zoom);
  emit orbited(0, 0, zoom);
}

}  // namespace thead::app
