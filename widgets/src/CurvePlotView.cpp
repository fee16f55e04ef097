#include "thead/widgets/CurvePlotView.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>

namespace thead::widgets {

CurvePlotView::CurvePlotView(QWidget* parent) : QWidget(parent) { setMinimumHeight(80); }

void CurvePlotView::setCurves(std::vector<Curve> curves) {
  curves_ = std::move(curves);
  double t0 = 1e300, t1 = -1e300;
  for (const auto& c : curves_)
    if (!c.times.empty()) t0 = std::min(t0, c.times.front()), t1 = std::max(t1, c.times.back());
  if (t1 > t0) visible_ = {core::Seconds(t0), core::Seconds(t1)};
  fitRange();
  update();
}

void CurvePlotView::setPhones(const core::Tier& phones) {
  phones_ = phones;
  update();
}

void CurvePlotView::setVisibleRange(core::TimeRange range) {
  if (range.duration().count() <= 0) return;
  visible_ = range;
  update();
}

void CurvePlotView::setValueRange(double lo, double hi) {
  if (!(hi > lo)) return;
  lo_ = lo, hi_ = hi, fixedRange_ = true;
  update();
}

void CurvePlotView::setCursor(core::Seconds t) {
  cursor_ = t;
  update();
}

void CurvePlotView::setHighlights(std::vector<std::pair<core::TimeRange, QColor>> highlights) {
  highlights_ = std::move(highlights);
  update();
}

void CurvePlotView::setReferenceLine(double value) {
  reference_ = value;
  update();
}

void CurvePlotView::fitRange() {
  if (fixedRange_) return;
  double lo = 1e300, hi = -1e300;
  for (const auto& c : curves_)
    for (double v : c.values)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi >= lo)) lo = 0, hi = 1;
  const double pad = std::max(1e-6, 0.08 * (hi - lo));
  lo_ = lo - pad, hi_ = hi + pad;
}

double CurvePlotView::xOf(double s) const {
  return kMargin + (s - visible_.begin.count()) / visible_.duration().count() * (width() - 2 * kMargin);
}

double CurvePlotView::yOf(double v) const {
  const double top = kLabelBand + kMargin, bottom = height() - kMargin;
  return bottom - (v - lo_) / (hi_ - lo_) * (bottom - top);
}

void CurvePlotView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing);
  p.fillRect(rect(), palette().base());
  for (const auto& [range, colour] : highlights_) {
    const double x0 = xOf(range.begin.count()), x1 = xOf(range.end.count());
    p.fillRect(QRectF(x0, kLabelBand, x1 - x0, height() - kLabelBand), colour);
  }
  if (std::isfinite(reference_)) {
    p.setPen(QPen(QColor(120, 120, 120), 1, Qt::DotLine));
    p.drawLine(QPointF(kMargin, yOf(reference_)), QPointF(width() - kMargin, yOf(reference_)));
  }
  // Phone boundaries and labels behind the curves.
  p.setPen(QPen(QColor(190, 190, 190), 1, Qt::DashLine));
  for (const auto& iv : phones_.intervals) {
    const double x0 = xOf(iv.range.begin.count()), x1 = xOf(iv.range.end.count());
    if (x1 < 0 || x0 > width()) continue;
    p.drawLine(QPointF(x0, kLabelBand), QPointF(x0, height()));
    p.setPen(palette().text().color());
    p.drawText(QRectF(x0, 0, std::max(1.0, x1 - x0), kLabelBand), Qt::AlignCenter, QString::fromStdString(iv.text));
    p.setPen(QPen(QColor(190, 190, 190), 1, Qt::DashLine));
  }
  // Curves, broken at NaNs.
  for (const auto& c : curves_) {
    QPainterPath path;
    bool pen = false;
    for (size_t i = 0; i < c.times.size() && i < c.values.size(); ++i) {
      if (!std::isfinite(c.values[i])) {
        pen = false;
        continue;
      }
      const QPointF q(xOf(c.times[i]), yOf(c.values[i]));
      if (pen) path.lineTo(q);
      else path.moveTo(q), pen = true;
    }
    p.setPen(QPen(c.colour, 2));
    p.drawPath(path);
  }
  // Legend and cursor.
  int lx = kMargin + 4;
  for (const auto& c : curves_) {
    p.setPen(QPen(c.colour, 2));
    p.drawText(QPointF(lx, height() - kMargin - 4), c.name);
    lx += p.fontMetrics().horizontalAdvance(c.name) + 12;
  }
  p.setPen(QPen(QColor(0, 0, 0), 1));
  const double cx = xOf(cursor_.count());
  p.drawLine(QPointF(cx, 0), QPointF(cx, height()));
}

void CurvePlotView::mousePressEvent(QMouseEvent* event) {
  const double s = visible_.begin.count() + (event->position().x() - kMargin) / std::max(1, width() - 2 * kMargin) * visible_.duration().count();
  setCursor(core::Seconds(s));
  emit timeClicked(s);
}

}  // namespace thead::widgets
