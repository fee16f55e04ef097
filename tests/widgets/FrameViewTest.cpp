#include <QApplication>
#include <QImage>
#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>

#include "thead/widgets/FrameView.h"

using namespace thead;

namespace {
QImage checker() {
  QImage img(100, 80, QImage::Format_RGB32);
  img.fill(QColor(20, 20, 120));
  for (int y = 30; y < 40; ++y)
    for (int x = 50; x < 60; ++x) img.setPixelColor(x, y, QColor(250, 250, 250));  // a white square at 50..59, 30..39
  return img;
}
}  // namespace

TEST(FrameView, ImagePixelsAndOverlaysLineUpAtAnyZoom) {
  ASSERT_NE(QApplication::instance(), nullptr);
  widgets::FrameView view;
  view.resize(200, 160);
  view.setImage(checker());
  EXPECT_NEAR(view.zoom(), 2.0, 1e-9) << "fitted";
  // Pixel centre (54.5, 34.5) of the square, and the mapping's round trip.
  const QPointF w = view.imageToWidget({54.5, 34.5});
  EXPECT_NEAR(w.x(), 110, 1e-9);
  EXPECT_NEAR(w.y(), 70, 1e-9);
  const QPointF back = view.widgetToImage(w);
  EXPECT_NEAR(back.x(), 54.5, 1e-9);
  EXPECT_NEAR(back.y(), 34.5, 1e-9);
  QImage shot = view.grab().toImage();
  EXPECT_GT(shot.pixelColor(110, 70).red(), 200) << "the square where the mapping says";
  // A point drawn on it is green there.
  view.setPoints({{"mouth-left", {54.5, 34.5}}});
  view.setShowNames(false);
  shot = view.grab().toImage();
  const QColor c = shot.pixelColor(static_cast<int>(w.x()) + 3, static_cast<int>(w.y()));
  EXPECT_GT(c.green(), 150);
  EXPECT_LT(c.blue(), 150);
  // Zoom about a widget point keeps the image point under it.
  const QPointF about(60, 50);
  const QPointF under = view.widgetToImage(about);
  view.setZoom(6, about);
  EXPECT_NEAR(view.zoom(), 6, 1e-9);
  const QPointF still = view.widgetToImage(about);
  EXPECT_NEAR(still.x(), under.x(), 1e-9);
  EXPECT_NEAR(still.y(), under.y(), 1e-9);
}

TEST(FrameView, DragPansAndClickReportsTheImagePosition) {
  widgets::FrameView view;
  view.resize(200, 160);
  view.setImage(checker());
  QSignalSpy spy(&view, &widgets::FrameView::imageClicked);
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(110, 70));
  ASSERT_EQ(spy.count(), 1);
  const QPointF p = spy.at(0).at(0).toPointF();
  EXPECT_NEAR(p.x(), 54.5, 0.6);
  EXPECT_NEAR(p.y(), 34.5, 0.6);
  // Drag by (20, 10): the same image point is now 20, 10 further.
  const QPointF before = view.imageToWidget({10, 10});
  QTest::mousePress(&view, Qt::LeftButton, {}, QPoint(100, 80));
  QMouseEvent move(QEvent::MouseMove, QPointF(120, 90), QPointF(120, 90), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(&view, &move);
  QTest::mouseRelease(&view, Qt::LeftButton, {}, QPoint(120, 90));
  const QPointF after = view.imageToWidget({10, 10});
  EXPECT_NEAR(after.x() - before.x(), 20, 1e-9);
  EXPECT_NEAR(after.y() - before.y(), 10, 1e-9);
  EXPECT_EQ(spy.count(), 1) << "a drag is no click";
}
