// The examiner's editing widgets: boundaries dragged and labels retyped on the timeline, the
// waveform's context and selection, the shared cursor, the progress dialog with Cancel, the
// frame strip.
#include <QApplication>
#include <QLineEdit>
#include <QProgressDialog>
#include <QSignalSpy>
#include <QTest>
#include <QTimer>
#include <cmath>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "thead/widgets/CurvePlotView.h"
#include "thead/widgets/FrameStrip.h"
#include "thead/widgets/ProgressDialog.h"
#include "thead/widgets/TimeCursor.h"
#include "thead/widgets/TimelineView.h"
#include "thead/widgets/WaveformView.h"

using namespace thead;

namespace {
core::LabelTimeline phonesAndWords() {
  core::LabelTimeline tl;
  tl.extent = {core::Seconds(0), core::Seconds(1)};
  core::Tier ph = core::Tier::intervalTier("phones"), w = core::Tier::intervalTier("words");
  ph.intervals = {{{core::Seconds(0.2), core::Seconds(0.5)}, "m"}, {{core::Seconds(0.5), core::Seconds(0.8)}, "aa"}};
  w.intervals = {{{core::Seconds(0.2), core::Seconds(0.8)}, "ma"}};
  tl.tiers = {ph, w};
  return tl;
}
}  // namespace

TEST(TimelineEditing, DraggingABoundaryReportsTheMoveSnappedToFrames) {
  widgets::TimelineView view;
  view.setTimeline(phonesAndWords());
  view.resize(500, 56);  // 500 px per second
  QSignalSpy spy(&view, &widgets::TimelineView::boundaryDragged);
  // Not editable: a press at the boundary only moves the cursor.
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(250, 10));
  EXPECT_EQ(spy.count(), 0);
  view.setEditable(true);
  view.setSnap(core::Seconds(0.04));
  QTest::mousePress(&view, Qt::LeftButton, {}, QPoint(251, 10));  // 2 px from 0.5 s
  QTest::mouseMove(&view, QPoint(290, 10));
  QTest::mouseRelease(&view, Qt::LeftButton, {}, QPoint(290, 10));
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toString(), "phones");
  EXPECT_NEAR(spy.at(0).at(1).toDouble(), 0.5, 1e-9);
  EXPECT_NEAR(spy.at(0).at(2).toDouble(), 0.56, 1e-9);  // 0.58 s snapped to the 40 ms grid
  // Far from any boundary a press is a click.
  QSignalSpy clicks(&view, &widgets::TimelineView::timeClicked);
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(320, 10));
  EXPECT_EQ(clicks.count(), 1);
  EXPECT_EQ(spy.count(), 1);
}

TEST(TimelineEditing, ADoubleClickRetypesALabelAndEscapeDropsIt) {
  widgets::TimelineView view;
  view.setTimeline(phonesAndWords());
  view.setEditable(true);
  view.resize(500, 56);
  view.show();
  QSignalSpy spy(&view, &widgets::TimelineView::labelEdited);
  QTest::mouseDClick(&view, Qt::LeftButton, {}, QPoint(320, 10));
  auto* ed = view.findChild<QLineEdit*>("labelEditor");
  ASSERT_NE(ed, nullptr);
  EXPECT_EQ(ed->text(), "aa");
  ed->setText("ae");
  QTest::keyClick(ed, Qt::Key_Return);
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toString(), "phones");
  EXPECT_EQ(spy.at(0).at(1).toInt(), 1);
  EXPECT_EQ(spy.at(0).at(2).toString(), "ae");
  QCoreApplication::processEvents();
  QTest::mouseDClick(&view, Qt::LeftButton, {}, QPoint(320, 38));  // the word
  ed = view.findChild<QLineEdit*>("labelEditor");
  ASSERT_NE(ed, nullptr);
  QTest::keyClick(ed, Qt::Key_Escape);
  EXPECT_EQ(spy.count(), 1);
}

TEST(WaveformView, ShowsTheContextAboutTheCursorAndSelects) {
  widgets::WaveformView view;
  std::vector<float> s(16000, 0.0f);  // 1 s of silence with a 50 ms tone at 0.5 s
  for (int i = 8000; i < 8800; ++i) s[i] = 0.8f * std::sin(i * 0.3f);
  view.setAudio(s, 16000);
  view.resize(400, 100);
  view.setContext(core::Seconds(0.1));
  view.setCursor(core::Seconds(0.5));
  EXPECT_NEAR(view.visibleRange().begin.count(), 0.4, 1e-9);
  QImage img = view.grab().toImage();
  auto inkAt = [&](int x) {
    int n = 0;
    for (int y = 0; y < img.height(); ++y) n += img.pixelColor(x, y).blue() > img.pixelColor(x, y).red() + 60;
    return n;
  };
  EXPECT_GT(inkAt(static_cast<int>(view.xOf(core::Seconds(0.52)))), 40);  // the tone spans much of the height
  EXPECT_LT(inkAt(static_cast<int>(view.xOf(core::Seconds(0.45)))), 5);   // silence: a line
  // The wheel widens the context and says so.
  QSignalSpy range(&view, &widgets::WaveformView::visibleRangeChanged);
  QWheelEvent wheel(QPointF(200, 50), view.mapToGlobal(QPointF(200, 50)), {}, QPoint(0, -120), Qt::NoButton,
                    Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(&view, &wheel);
  ASSERT_EQ(range.count(), 1);
  EXPECT_NEAR(view.context().count(), 0.125, 1e-9);
  // A drag selects.
  QSignalSpy sel(&view, &widgets::WaveformView::selectionChanged);
  QTest::mousePress(&view, Qt::LeftButton, {}, QPoint(100, 50));
  QTest::mouseMove(&view, QPoint(300, 50));
  QTest::mouseRelease(&view, Qt::LeftButton, {}, QPoint(300, 50));
  ASSERT_EQ(sel.count(), 1);
  EXPECT_NEAR(sel.at(0).at(0).toDouble(), view.timeAt(100).count(), 1e-6);
  EXPECT_NEAR(sel.at(0).at(1).toDouble(), view.timeAt(300).count(), 1e-6);
}

TEST(TimeCursor, AClickInOneViewMovesTheCursorOfAll) {
  widgets::TimeCursor cursor;
  widgets::TimelineView timeline;
  widgets::CurvePlotView plot;
  widgets::WaveformView wave;
  timeline.setTimeline(phonesAndWords());
  timeline.resize(500, 56);
  cursor.bind(&timeline);
  cursor.bind(&plot);
  cursor.bind(&wave);
  QTest::mouseClick(&timeline, Qt::LeftButton, {}, QPoint(150, 10));
  EXPECT_NEAR(cursor.time().count(), 0.3, 1e-3);
  EXPECT_NEAR(plot.cursor().count(), 0.3, 1e-3);
  EXPECT_NEAR(wave.cursor().count(), 0.3, 1e-3);
}

TEST(ProgressDialog, ShowsReportsCancelsAndRethrows) {
  // Reports arrive; the work finishes.
  widgets::ProgressOutcome done = widgets::runWithProgress(nullptr, "counting", [](core::ProgressSink& p) {
    for (int i = 0; i <= 10; ++i) p.report(i / 10.0, "step");
  });
  EXPECT_FALSE(done.cancelled);
  EXPECT_EQ(done.reports, 11);
  // Cancel pressed while the work runs: the work sees it and stops.
  QProgressDialog* dialog = nullptr;
  int steps = 0;
  QTimer::singleShot(200, [&] {
    if (dialog) dialog->cancel();
  });
  widgets::ProgressOutcome c = widgets::runWithProgress(
      nullptr, "waiting",
      [&](core::ProgressSink& p) {
        while (!p.cancelRequested() && steps < 1000) {
          p.report(steps / 1000.0, "waiting");
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
          ++steps;
        }
      },
      &dialog);
  EXPECT_TRUE(c.cancelled);
  EXPECT_LT(steps, 1000);
  // An error in the work reaches the caller.
  EXPECT_THROW(
      widgets::runWithProgress(nullptr, "failing", [](core::ProgressSink&) { throw std::runtime_error("bad"); }),
      std::runtime_error);
}

TEST(FrameStrip, DrawsFramesInOrderAndPicksOne) {
  widgets::FrameStrip strip;
  std::vector<widgets::StripFrame> frames;
  for (int i = 0; i < 4; ++i) {
    QImage img(40, 30, QImage::Format_RGB32);
    img.fill(QColor(60 * i, 0, 0));
    frames.push_back({img, QString::number(i), i == 2});
  }
  strip.setFrames(frames);
  strip.resize(400, 120);
  QImage shot = strip.grab().toImage();
  EXPECT_GT(shot.pixelColor(strip.frameRect(3).center()).red(),
            shot.pixelColor(strip.frameRect(1).center()).red() + 100);
  QSignalSpy spy(&strip, &widgets::FrameStrip::frameClicked);
  QTest::mouseClick(&strip, Qt::LeftButton, {}, strip.frameRect(2).center());
  ASSERT_EQ(spy.count(), 1);
  EXPECT_EQ(spy.at(0).at(0).toInt(), 2);
  EXPECT_EQ(strip.current(), 2);
}

TEST(CurvePlotView, ARightAxisCurveGetsItsOwnRange) {
  widgets::CurvePlotView view;
  view.resize(400, 200);
  widgets::Curve h{"height", QColor(200, 0, 0), {0, 1}, {0, 10}}, w{"width", QColor(0, 0, 200), {0, 1}, {40, 60}, 1};
  view.setCurves({h, w});
  // Both curves span the plot's height, each on its own axis.
  EXPECT_NEAR(view.yOf(10, 0), view.yOf(60, 1), 1e-9);
  EXPECT_NEAR(view.yOf(0, 0), view.yOf(40, 1), 1e-9);
  EXPECT_LT(view.yOf(10, 0), view.yOf(0, 0));
  // A fixed left range leaves the right one fitted.
  view.setValueRange(-1, 20);
  EXPECT_NEAR(view.yOf(20, 0), view.yOf(60, 1), 1.0 * 0.08 * 200);
  EXPECT_GT(view.yOf(10, 0), view.yOf(60, 1));
}
