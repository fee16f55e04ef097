#include <QApplication>
#include <QImage>
#include <QSignalSpy>
#include <QTest>
#include <cmath>

#include <gtest/gtest.h>

#include "thead/widgets/CurvePlotView.h"

using namespace thead;

namespace {

widgets::Curve line(const QString& name, QColor colour, double value) {
  widgets::Curve c{name, colour, {}, {}};
  for (int i = 0; i <= 20; ++i) c.times.push_back(i * 0.1), c.values.push_back(value);
  return c;
}

}  // namespace

TEST(CurvePlotView, DrawsCurvesWhereTheirValuesAreAndThePhoneBoundaries) {
  ASSERT_NE(QApplication::instance(), nullptr);
  widgets::CurvePlotView view;
  view.resize(412, 220);
  view.setCurves({line("recorded", QColor(0, 0, 255), 2.0), line("synthesized", QColor(255, 0, 0), 6.0)});
  view.setValueRange(0, 8);
  core::Tier ph = core::Tier::intervalTier("phones");
  ph.intervals = {{{core::Seconds(0.0), core::Seconds(1.0)}, "sil"}, {{core::Seconds(1.0), core::Seconds(2.0)}, "m"}};
  view.setPhones(ph);
  const QImage img = view.grab().toImage();
  const int x = static_cast<int>(view.xOf(0.5));
  const QColor blue = img.pixelColor(x, static_cast<int>(std::lround(view.yOf(2.0))));
  const QColor red = img.pixelColor(x, static_cast<int>(std::lround(view.yOf(6.0))));
  EXPECT_GT(blue.blue(), blue.red() + 100) << "the 2.0 curve at its height";
  EXPECT_GT(red.red(), red.blue() + 100) << "the 6.0 curve at its height";
  EXPECT_LT(view.yOf(6.0), view.yOf(2.0)) << "larger values higher up";
  // The boundary at 1 s is drawn (a grey dash) between the curves.
  bool grey = false;
  const int bx = static_cast<int>(std::lround(view.xOf(1.0)));
  for (int y = static_cast<int>(view.yOf(5.0)); y < static_cast<int>(view.yOf(3.0)); ++y) {
    const QColor c = img.pixelColor(bx, y);
    grey |= c.red() < 230 && std::abs(c.red() - c.blue()) < 20;
  }
  EXPECT_TRUE(grey);
  // Gaps (NaN) break a curve instead of drawing through them.
  widgets::Curve gap = line("gap", QColor(0, 160, 0), 4.0);
  for (int i = 8; i <= 12; ++i) gap.values[i] = NAN;
  view.setCurves({gap});
  const QImage img2 = view.grab().toImage();
  EXPECT_GT(img2.pixelColor(static_cast<int>(view.xOf(0.3)), static_cast<int>(std::lround(view.yOf(4.0)))).green(),
            120);
  const QColor hole =
      img2.pixelColor(static_cast<int>(view.xOf(1.0)) + 3, static_cast<int>(std::lround(view.yOf(4.0))));
  EXPECT_FALSE(hole.green() > 120 && hole.red() < 80) << "no curve across the gap";
}

TEST(CurvePlotView, ClickReportsTheTimeAndMovesTheCursor) {
  widgets::CurvePlotView view;
  view.resize(412, 200);
  view.setCurves({line("a", Qt::black, 1.0)});
  QSignalSpy spy(&view, &widgets::CurvePlotView::timeClicked);
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(static_cast<int>(view.xOf(1.5)), 100));
  ASSERT_EQ(spy.count(), 1);
  EXPECT_NEAR(spy.at(0).at(0).toDouble(), 1.5, 0.01);
  EXPECT_NEAR(view.cursor().count(), 1.5, 0.01);
}
