#include "thead/widgets/TimelineView.h"

#include <QMouseEvent>
#include <QPainter>

namespace thead::widgets {

TimelineView::TimelineView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(kRowHeight);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
}

void TimelineView::setTimeline(const core::LabelTimeline& timeline) {
  timeline_ = timeline;
  visible_ = timeline.extent.duration().count() > 0 ? timeline.extent
                                                    : core::TimeRange{core::Seconds(0.0), core::Seconds(1.0)};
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
  p.setPen(QPen(QColor(0, 0, 0), 1));
  double cx = xOf(cursor_);
  p.drawLine(QPointF(cx, 0), QPointF(cx, height()));
}

void TimelineView::mousePressEvent(QMouseEvent* event) {
  core::Seconds t = timeAt(event->position().x());
  setCursor(t);
  emit timeClicked(t.count());
}

}  // namespace thead::widgets
