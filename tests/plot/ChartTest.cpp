#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/plot/Chart.h"

using namespace thead::core;

TEST(Chart, PointsLandWhereTheAxesSay) {
  ChartOptions o;
  o.width = 400;
  o.height = 300;
  o.xMin = 0;
  o.xMax = 10;
  o.yMin = 0;
  o.yMax = 1;
  ChartSeries s;
  s.x = {0, 10};
  s.y = {0, 1};
  s.lines = false;
  s.color = {255, 0, 0};
  cv::Mat img = renderChart(o, {s});
  // Plot area: left 90, right 45, top 25, bottom 65 -> (90, 235) is (0, 0) and (355, 25) is (10, 1).
  auto red = [&](int x, int y) {
    auto p = img.at<cv::Vec3b>(y, x);
    return p[2] == 255 && p[1] == 0 && p[0] == 0;
  };
  EXPECT_TRUE(red(90, 235));
  EXPECT_TRUE(red(355, 25));
  EXPECT_FALSE(red(200, 130));
}

TEST(Chart, LogAxisAndBadOptions) {
  ChartOptions o;
  o.logX = true;
  ChartSeries s;
  s.x = {10, 1000, 100000};
  s.y = {0.1, 0.5, 1.0};
  cv::Mat img = renderChart(o, {s});
  EXPECT_EQ(img.cols, 900);
  ChartOptions bad;
  bad.width = 10;
  EXPECT_FALSE(bad.isValid());
  thead::test::TempDir dir;
  EXPECT_THROW(writePng(dir / "no/such/dir/x.png", img), IoError);
}

TEST(Chart, LogYPutsEachDecadeAnEqualStepApartAndLeavesOutPointsAtOrBelowZero) {
  ChartOptions o;
  o.width = 400;
  o.height = 300;
  o.xMin = 0;
  o.xMax = 10;
  o.logY = true;
  o.yMin = 1;
  o.yMax = 1000;
  ChartSeries s;
  s.x = {0, 5, 10, 7};
  s.y = {1, 31.6227766, 1000, 0};  // the last cannot be drawn on decades
  s.lines = false;
  s.color = {255, 0, 0};
  cv::Mat img = renderChart(o, {s});
  auto red = [&](int x, int y) {
    auto p = img.at<cv::Vec3b>(y, x);
    return p[2] == 255 && p[1] == 0 && p[0] == 0;
  };
  // The area of the test above: y 235 is 10^0, y 25 is 10^3, so 10^1.5 is halfway, at y 130.
  EXPECT_TRUE(red(90, 235));
  EXPECT_TRUE(red(223, 130));
  EXPECT_TRUE(red(355, 25));
  EXPECT_FALSE(red(276, 235));  // x = 7, y = 0: left out, not drawn at the bottom
  ChartOptions bad = o;
  bad.yMin = 0;
  EXPECT_FALSE(bad.isValid());
}
