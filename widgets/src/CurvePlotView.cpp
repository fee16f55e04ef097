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
  lo_[0] = lo, hi_[0] = hi, fixedRange_ = true;
  fitRange();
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
  for (int axis = fixedRange_ ? 1 : 0; axis < 2; ++axis) {
    double lo = 1e300, hi = -1e300;
    for (const auto& c : curves_)
      if (c.axis == axis)
        for (double v : c.values)
          if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!(hi >= lo)) lo = 0, hi = 1;
    const double pad = std::max(1e-6, 0.08 * (hi - lo));
    lo_[axis] = lo - pad, hi_[axis] = hi + pad;
  }
}

double CurvePlotView::xOf(double s) const {
  return kMargin + (s - visible_.begin.count()) / visible_.duration().count() * (width() - 2 * kMargin);
}

double CurvePlotView::yOf(double v, int axis) const {
  const int a = axis == 1 ? 1 : 0;
  const double top = kLabelBand + kMargin, bottom = height() - kMargin;
  return bottom - (v - lo_[a]) / (hi_[a] - lo_[a]) * (bottom - top);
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
      const QPointF q(xOf(c.times[i]), yOf(c.values[i], c.axis));
      if (pen)
        path.lineTo(q);
      else
        path.moveTo(q), pen = true;
    }
    p.setPen(QPen(c.colour, 2));
    p.drawPath(path);
  }
  // Each axis' range at its edge, in its curves' colour.
  for (int axis = 0; axis < 2; ++axis) {
    const Curve* first = nullptr;
    for (const auto& c : curves_)
      if (c.axis == axis && !first) first = &c;
    if (!first) continue;
    p.setPen(first->colour);
    const Qt::Alignment side = axis == 0 ? Qt::AlignLeft : Qt::AlignRight;
    const QRectF band(kMargin + 2, kLabelBand, width() - 2 * kMargin - 4, height() - kLabelBand - kMargin);
    p.drawText(band, side | Qt::AlignTop, QString::number(hi_[axis], 'g', 3));
    p.drawText(band.adjusted(0, 0, 0, -16), side | Qt::AlignBottom, QString::number(lo_[axis], 'g', 3));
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
  const double s = visible_.begin.count() +
                   (event->position().x() - kMargin) / std::max(1, width() - 2 * kMargin) * visible_.duration().count();
  setCursor(core::Seconds(s));
  emit timeClicked(s);
}

}  // namespace thead::widgets
