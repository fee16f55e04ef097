#include "thead/widgets/FrameStrip.h"

#include <QMouseEvent>
#include <QPainter>
#include <algorithm>

namespace thead::widgets {

FrameStrip::FrameStrip(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(60);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
}

void FrameStrip::setFrames(std::vector<StripFrame> frames) {
  frames_ = std::move(frames);
  current_ = std::min(current_, static_cast<int>(frames_.size()) - 1);
  updateGeometry();
  update();
}

void FrameStrip::setCurrent(int index) {
  current_ = index;
  update();
}

int FrameStrip::cellWidth() const {
  const int n = std::max<int>(1, static_cast<int>(frames_.size()));
  return std::max(8, (width() - kGap) / n - kGap);
}

QRect FrameStrip::frameRect(int i) const {
  const int w = cellWidth();
  int h = height() - kCaption - 2 * kGap;
  if (!frames_.empty() && !frames_[0].image.isNull())
    h = std::min(h, w * frames_[0].image.height() / std::max(1, frames_[0].image.width()));
  return {kGap + i * (w + kGap), kGap, w, std::max(4, h)};
}

int FrameStrip::heightForWidth(int w) const {
  const int n = std::max<int>(1, static_cast<int>(frames_.size()));
  const int cell = std::max(8, (w - kGap) / n - kGap);
  double aspect = 0.75;
  if (!frames_.empty() && !frames_[0].image.isNull())
    aspect = static_cast<double>(frames_[0].image.height()) / std::max(1, frames_[0].image.width());
  return static_cast<int>(cell * aspect) + kCaption + 3 * kGap;
}

QSize FrameStrip::sizeHint() const { return {800, heightForWidth(800)}; }

void FrameStrip::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().window());
  p.setRenderHint(QPainter::SmoothPixmapTransform);
  for (int i = 0; i < static_cast<int>(frames_.size()); ++i) {
    const QRect r = frameRect(i);
    if (!frames_[i].image.isNull()) p.drawImage(r, frames_[i].image);
    if (frames_[i].marked || i == current_) {
      p.setPen(QPen(i == current_ ? QColor(0, 0, 0) : QColor(220, 60, 40), i == current_ ? 3 : 2));
      p.drawRect(r.adjusted(-1, -1, 1, 1));
    }
    p.setPen(palette().text().color());
    p.drawText(QRect(r.left() - kGap / 2, r.bottom() + 2, r.width() + kGap, kCaption), Qt::AlignCenter,
               frames_[i].caption);
  }
}

void FrameStrip::mousePressEvent(QMouseEvent* event) {
  for (int i = 0; i < static_cast<int>(frames_.size()); ++i)
    if (frameRect(i).adjusted(-kGap / 2, 0, kGap / 2, kCaption).contains(event->position().toPoint())) {
      setCurrent(i);
      emit frameClicked(i);
      return;
    }
}

}  // namespace thead::widgets
