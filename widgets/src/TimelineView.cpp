#include "thead/widgets/TimelineView.h"

#include <QKeyEvent>
#include <QLineEdit>
#include <QMouseEvent>
#include <QPainter>
#include <cmath>

#include "thead/labels/LabelEdit.h"

namespace thead::widgets {

TimelineView::TimelineView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(kRowHeight);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
  setMouseTracking(true);
}

void TimelineView::setTimeline(const core::LabelTimeline& timeline) {
  timeline_ = timeline;
  visible_ = timeline.extent.duration().count() > 0 ? timeline.extent
                                                    : core::TimeRange{core::Seconds(0.0), core::Seconds(1.0)};
  updateGeometry();
  update();
}

void TimelineView::updateTimeline(const core::LabelTimeline& timeline) {
  timeline_ = timeline;
  updateGeometry();
  update();
}

void TimelineView::setVisibleRange(core::TimeRange range) {
  if (range.duration().count() <= 0) return;
  visible_ = range;
  update();
}

void TimelineView::setCursor(core::Seconds t) {
  cursor_ = t;
  update();
}

QSize TimelineView::sizeHint() const {
  return {600, kRowHeight * std::max<int>(1, static_cast<int>(timeline_.tiers.size()))};
}

double TimelineView::xOf(core::Seconds t) const {
  return (t - visible_.begin).count() / visible_.duration().count() * width();
}

core::Seconds TimelineView::timeAt(double x) const {
  return visible_.begin + visible_.duration() * (x / std::max(1, width()));
}

std::optional<std::pair<int, core::Seconds>> TimelineView::boundaryAt(QPointF pos) const {
  const int row = static_cast<int>(pos.y()) / kRowHeight;
  if (row < 0 || row >= static_cast<int>(timeline_.tiers.size())) return std::nullopt;
  const core::Tier& tier = timeline_.tiers[row];
  if (tier.kind != core::TierKind::Interval) return std::nullopt;
  std::optional<std::pair<int, core::Seconds>> best;
  double bestDx = kGrabPx + 0.5;
  for (core::Seconds b : core::boundaries(tier)) {
    const double dx = std::abs(xOf(b) - pos.x());
    if (dx < bestDx) bestDx = dx, best = std::make_pair(row, b);
  }
  return best;
}

void TimelineView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().base());
  const QColor box[2] = {QColor(220, 232, 245), QColor(232, 245, 220)};
  for (size_t row = 0; row < timeline_.tiers.size(); ++row) {
    const auto& tier = timeline_.tiers[row];
    int y = static_cast<int>(row) * kRowHeight;
    if (tier.kind == core::TierKind::Interval) {
      for (size_t i = 0; i < tier.intervals.size(); ++i) {
        const auto& iv = tier.intervals[i];
        double x0 = xOf(iv.range.begin), x1 = xOf(iv.range.end);
        if (x1 < 0 || x0 > width()) continue;
        QRectF r(x0, y + 2, std::max(1.0, x1 - x0), kRowHeight - 4);
        p.fillRect(r, box[i % 2]);
        p.setPen(palette().text().color());
        p.drawRect(r);
        p.drawText(r, Qt::AlignCenter, QString::fromStdString(iv.text));
      }
    } else {
      p.setPen(QPen(QColor(200, 60, 60), 2));
      for (const auto& pt : tier.points) {
        double x = xOf(pt.time);
        p.drawLine(QPointF(x, y + 2), QPointF(x, y + kRowHeight - 2));
        p.drawText(QPointF(x + 3, y + kRowHeight - 8), QString::fromStdString(pt.text));
      }
    }
    p.setPen(palette().mid().color());
    p.drawLine(0, y + kRowHeight - 1, width(), y + kRowHeight - 1);
  }
  if (drag_) {
    // Where the dragged boundary goes, across every row (aligned tiers move with it).
    p.setPen(QPen(QColor(220, 40, 40), 2, Qt::DashLine));
    const double x = xOf(drag_->to);
    p.drawLine(QPointF(x, 0), QPointF(x, height()));
  }
  p.setPen(QPen(QColor(0, 0, 0), 1));
  double cx = xOf(cursor_);
  p.drawLine(QPointF(cx, 0), QPointF(cx, height()));
}

void TimelineView::mousePressEvent(QMouseEvent* event) {
  if (editable_ && event->button() == Qt::LeftButton) {
    if (auto b = boundaryAt(event->position())) {
      drag_ = Drag{b->first, b->second, b->second};
      update();
      return;
    }
  }
  core::Seconds t = timeAt(event->position().x());
  setCursor(t);
  emit timeClicked(t.count());
}

void TimelineView::mouseMoveEvent(QMouseEvent* event) {
  if (drag_) {
    core::Seconds t = timeAt(event->position().x());
    if (snap_.count() > 0) t = snap_ * std::round(t / snap_);
    drag_->to = std::clamp(t, timeline_.extent.begin, timeline_.extent.end);
    update();
    return;
  }
  QWidget::setCursor(editable_ && boundaryAt(event->position()) ? Qt::SizeHorCursor : Qt::ArrowCursor);
}

void TimelineView::mouseReleaseEvent(QMouseEvent*) {
  if (!drag_) return;
  const Drag d = *drag_;
  drag_.reset();
  update();
  if (std::abs((d.to - d.from).count()) > core::kBoundaryTolerance.count())
    emit boundaryDragged(QString::fromStdString(timeline_.tiers[d.row].name), d.from.count(), d.to.count());
}

void TimelineView::mouseDoubleClickEvent(QMouseEvent* event) {
  if (!editable_) return;
  const int row = static_cast<int>(event->position().y()) / kRowHeight;
  if (row < 0 || row >= static_cast<int>(timeline_.tiers.size())) return;
  const core::Tier& tier = timeline_.tiers[row];
  if (tier.kind != core::TierKind::Interval) return;
  const core::Seconds t = timeAt(event->position().x());
  for (size_t i = 0; i < tier.intervals.size(); ++i) {
    const auto& iv = tier.intervals[i];
    if (!iv.range.contains(t)) continue;
    delete editor_;
    editor_ = new QLineEdit(QString::fromStdString(iv.text), this);
    editor_->setObjectName("labelEditor");
    const double x0 = std::max(0.0, xOf(iv.range.begin));
    editor_->setGeometry(static_cast<int>(x0), row * kRowHeight + 2,
                         std::max(60, static_cast<int>(xOf(iv.range.end) - x0)), kRowHeight - 4);
    const QString name = QString::fromStdString(tier.name);
    const int index = static_cast<int>(i);
    QLineEdit* ed = editor_;
    connect(ed, &QLineEdit::returnPressed, this, [this, ed, name, index] {
      const QString text = ed->text().trimmed();
      editor_ = nullptr;
      ed->deleteLater();
      if (!text.isEmpty()) emit labelEdited(name, index, text);
    });
    ed->installEventFilter(this);
    ed->show();
    ed->setFocus();
    ed->selectAll();
    return;
  }
}

bool TimelineView::eventFilter(QObject* watched, QEvent* event) {
  if (watched == editor_ && event->type() == QEvent::KeyPress &&
      static_cast<QKeyEvent*>(event)->key() == Qt::Key_Escape) {
    editor_->deleteLater();
    editor_ = nullptr;
    setFocus();
    return true;
  }
  return QWidget::eventFilter(watched, event);
}

}  // namespace thead::widgets
