#pragma once
// Curves over time with the phoneme boundaries behind them (thesis Fig. 3.15 style): the mouth
// height and width of a sentence, recorded against synthesized, with the phone labels along
// the top, a shared cursor, and a click that reports the time under the mouse. The y axis
// spans the curves' values (with a margin) unless set; values are in the curves' own unit.

#include <QColor>
#include <QString>
#include <QWidget>
#include <limits>
#include <utility>
#include <vector>

#include "thead/labels/LabelTimeline.h"

namespace thead::widgets {

struct Curve {
  QString name;
  QColor colour;
  std::vector<double> times;   ///< seconds, ascending
  std::vector<double> values;  ///< one per time; NaN: a gap
  int axis = 0;                ///< 0: the left value axis, 1: the right one (its own range, e.g. width beside height)
};

class CurvePlotView : public QWidget {
  Q_OBJECT
 public:
  explicit CurvePlotView(QWidget* parent = nullptr);

  void setCurves(std::vector<Curve> curves);
  const std::vector<Curve>& curves() const { return curves_; }
  /// Phone boundaries and labels drawn behind the curves (a phones tier; others ignored).
  void setPhones(const core::Tier& phones);
  void setVisibleRange(core::TimeRange range);
  core::TimeRange visibleRange() const { return visible_; }
  /// Fixes the y range of the left axis (lo < hi); otherwise it follows its curves.
  void setValueRange(double lo, double hi);
  void setCursor(core::Seconds t);
  core::Seconds cursor() const { return cursor_; }
  /// Stretches shaded behind the curves (e.g. a suggested correction), with a colour.
  void setHighlights(std::vector<std::pair<core::TimeRange, QColor>> highlights);
  /// A horizontal reference line at a value (e.g. the closed-lips threshold); NaN: none.
  void setReferenceLine(double value);

  /// Pixel position of a time and of a value (on an axis) in the plot area.
  double xOf(double seconds) const;
  double yOf(double value, int axis = 0) const;
  QSize sizeHint() const override { return {600, 220}; }

  static constexpr int kLabelBand = 18;  ///< the phone labels' strip at the top
  static constexpr int kMargin = 6;

 signals:
  void timeClicked(double seconds);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;

 private:
  std::vector<Curve> curves_;
  core::Tier phones_ = core::Tier::intervalTier("phones");
  core::TimeRange visible_{core::Seconds(0.0), core::Seconds(1.0)};
  double lo_[2] = {0, 0}, hi_[2] = {1, 1};
  bool fixedRange_ = false;
  core::Seconds cursor_{0.0};
  std::vector<std::pair<core::TimeRange, QColor>> highlights_;
  double reference_ = std::numeric_limits<double>::quiet_NaN();
  void fitRange();
};

}  // namespace thead::widgets
