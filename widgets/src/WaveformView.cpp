#include "thead/widgets/WaveformView.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace thead::widgets {

WaveformView::WaveformView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(60);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
}

void WaveformView::setAudio(std::vector<float> mono, int sampleRate) {
  samples_ = std::move(mono);
  rate_ = std::max(1, sampleRate);
  update();
}

core::Seconds WaveformView::duration() const { return core::Seconds(static_cast<double>(samples_.size()) / rate_); }

void WaveformView::setContext(core::Seconds halfWidth) {
  context_ = std::clamp(halfWidth, core::Seconds(0.01), core::Seconds(30.0));
  const core::TimeRange r = visibleRange();
  emit visibleRangeChanged(r.begin.count(), r.end.count());
  update();
}

void WaveformView::setCursor(core::Seconds t) {
  cursor_ = t;
  update();
}

core::TimeRange WaveformView::visibleRange() const { return {cursor_ - context_, cursor_ + context_}; }

void WaveformView::setSelection(std::optional<core::TimeRange> selection) {
  selection_ = selection;
  update();
}

double WaveformView::xOf(core::Seconds t) const {
  const core::TimeRange r = visibleRange();
  return (t - r.begin).count() / r.duration().count() * width();
}

core::Seconds WaveformView::timeAt(double x) const {
  const core::TimeRange r = visibleRange();
  return r.begin + r.duration() * (x / std::max(1, width()));
}

void WaveformView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(250, 250, 246));
  const double mid = height() / 2.0, half = height() / 2.0 - 2;
  if (selection_) {
    const double x0 = xOf(selection_->begin), x1 = xOf(selection_->end);
    p.fillRect(QRectF(x0, 0, x1 - x0, height()), QColor(255, 230, 160));
  }
  p.setPen(QColor(200, 200, 200));
  p.drawLine(QPointF(0, mid), QPointF(width(), mid));
  // Envelope: the min and max of the samples under each column.
  p.setPen(QColor(30, 80, 150));
  const int64_t n = static_cast<int64_t>(samples_.size());
  for (int x = 0; x < width(); ++x) {
    const int64_t a = static_cast<int64_t>(std::floor(timeAt(x).count() * rate_));
    const int64_t b = std::max(a + 1, static_cast<int64_t>(std::floor(timeAt(x + 1).count() * rate_)));
    if (b <= 0 || a >= n) continue;
    float lo = 1, hi = -1;
    for (int64_t i = std::max<int64_t>(0, a); i < std::min(n, b); ++i)
      lo = std::min(lo, samples_[i]), hi = std::max(hi, samples_[i]);
    if (hi < lo) continue;
    p.drawLine(QPointF(x, mid - hi * half), QPointF(x, mid - lo * half));
  }
  p.setPen(QPen(QColor(0, 0, 0), 1));
  const double cx = xOf(cursor_);
  p.drawLine(QPointF(cx, 0), QPointF(cx, height()));
  p.setPen(palette().text().color());
  p.drawText(QPointF(4, 14), QString("+-%1 ms").arg(std::lround(context_.count() * 1000)));
}

void WaveformView::wheelEvent(QWheelEvent* event) {
  const int steps = event->angleDelta().y() / 120;
  if (steps == 0) return;
  setContext(context_ * std::pow(1.25, -steps));
}

void WaveformView::mousePressEvent(QMouseEvent* event) {
  pressAt_ = timeAt(event->position().x());
  selecting_ = false;
}

void WaveformView::mouseMoveEvent(QMouseEvent* event) {
  if (!pressAt_) return;
  const core::Seconds t = timeAt(event->position().x());
  if (std::abs(xOf(t) - xOf(*pressAt_)) < 3 && !selecting_) return;
  selecting_ = true;
  setSelection(core::TimeRange{std::min(t, *pressAt_), std::max(t, *pressAt_)});
}

void WaveformView::mouseReleaseEvent(QMouseEvent*) {
  if (!pressAt_) return;
  if (selecting_ && selection_) {
    emit selectionChanged(selection_->begin.count(), selection_->end.count());
  } else {
    // A click: the cursor moves there (the window then follows it).
    const core::Seconds t = *pressAt_;
    setCursor(t);
    emit timeClicked(t.count());
  }
  pressAt_.reset();
  selecting_ = false;
}

}  // namespace thead::widgets
