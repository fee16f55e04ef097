#pragma once
// The one current time of a window, shared by all its views: a click in any view moves it, and
// every view shows it. bind() connects a view that has setCursor(core::Seconds) and a
// timeClicked(double) signal (TimelineView, WaveformView, CurvePlotView).

#include <QObject>

#include "thead/base/Time.h"

namespace thead::widgets {

class TimeCursor : public QObject {
  Q_OBJECT
 public:
  explicit TimeCursor(QObject* parent = nullptr) : QObject(parent) {}
  core::Seconds time() const { return time_; }

  template <class View>
  void bind(View* view) {
    connect(view, &View::timeClicked, this, [this](double s) { setTime(core::Seconds(s)); });
    connect(this, &TimeCursor::moved, view, [view](double s) { view->setCursor(core::Seconds(s)); });
    view->setCursor(time_);
  }

 public slots:
  /// Moves the cursor; emits moved() when it changes.
  void setTime(core::Seconds t) {
    if (t == time_) return;
    time_ = t;
    emit moved(t.count());
  }

 signals:
  void moved(double seconds);

 private:
  core::Seconds time_{0.0};
};

}  // namespace thead::widgets
