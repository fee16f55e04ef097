#include <QApplication>
#include <QImage>
#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>

#include "thead/widgets/TimelineView.h"

using namespace thead;

namespace {
void app() { ASSERT_NE(QApplication::instance(), nullptr) << "widgets/main.cpp creates the QApplication"; }

core::LabelTimeline twoTiers() {
  core::LabelTimeline tl;
  tl.extent = {core::Seconds(0), core::Seconds(2)};
  core::Tier ph = core::Tier::intervalTier("phones");
  ph.intervals = {{{core::Seconds(0.5), core::Seconds(1.0)}, "b"}};
  core::Tier tones = core::Tier::pointTier("tones");
  tones.points = {{core::Seconds(1.5), "H*"}};
  tl.tiers = {ph, tones};
  return tl;
}
}  // namespace

TEST(TimelineView, DrawsIntervalsWhereTheyAre) {
  app();
  widgets::TimelineView view;
  view.setTimeline(twoTiers());
  view.resize(400, 2 * widgets::TimelineView::kRowHeight);
  QImage img = view.grab().toImage();
  QColor background = img.pixelColor(50, 10);   // t = 0.25 s: gap
  QColor inInterval = img.pixelColor(120, 10);  // t = 0.6 s: inside "b"
  EXPECT_NE(background, inInterval);
  QColor pointTick = img.pixelColor(300, widgets::TimelineView::kRowHeight + 5);  // t = 1.5 s
  EXPECT_GT(pointTick.red(), pointTick.blue() + 60);
  EXPECT_EQ(view.sizeHint().height(), 2 * widgets::TimelineView::kRowHeight);
}

TEST(TimelineView, ClickMovesTheCursorAndReportsTheTime) {
  app();
  widgets::TimelineView view;
  view.setTimeline(twoTiers());
  view.resize(400, 56);
  QSignalSpy spy(&view, &widgets::TimelineView::timeClicked);
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(100, 10));
  ASSERT_EQ(spy.count(), 1);
  EXPECT_NEAR(spy.at(0).at(0).toDouble(), 0.5, 0.01);
  EXPECT_NEAR(view.cursor().count(), 0.5, 0.01);
}
