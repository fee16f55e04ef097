#include <vector>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/plot/Chart.h"

using namespace thead::core;

namespace {

/// A 400x300 chart of x in [0, 10] with the points drawn red, without lines. Its plot area: left
/// 90, right 45, top 25, bottom 65, so x = 0 is at 90 and x = 10 at 355, the lowest y at 235 and
/// the highest at 25.
cv::Mat redPoints(ChartOptions o, std::vector<double> x, std::vector<double> y) {
  o.width = 400;
  o.height = 300;
  o.xMin = 0;
  o.xMax = 10;
  ChartSeries s;
  s.x = std::move(x);
  s.y = std::move(y);
  s.lines = false;
  s.color = {255, 0, 0};
  return renderChart(o, {s});
}

bool red(const cv::Mat& img, int x, int y) {
  const auto p = img.at<cv::Vec3b>(y, x);
  return p[2] == 255 && p[1] == 0 && p[0] == 0;
}

}  // namespace

TEST(Chart, PointsLandWhereTheAxesSay) {
  ChartOptions o;
  o.yMin = 0;
  o.yMax = 1;
  const cv::Mat img = redPoints(o, {0, 10}, {0, 1});
  EXPECT_TRUE(red(img, 90, 235));  // (0, 0)
  EXPECT_TRUE(red(img, 355, 25));  // (10, 1)
  EXPECT_FALSE(red(img, 200, 130));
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
  o.logY = true;
  o.yMin = 1;
  o.yMax = 1000;
  // The last point cannot be drawn on decades.
  const cv::Mat img = redPoints(o, {0, 5, 10, 7}, {1, 31.6227766, 1000, 0});
  EXPECT_TRUE(red(img, 90, 235));    // 10^0
  EXPECT_TRUE(red(img, 223, 130));   // 10^1.5: halfway
  EXPECT_TRUE(red(img, 355, 25));    // 10^3
  EXPECT_FALSE(red(img, 276, 235));  // x = 7, y = 0: left out, not drawn at the bottom
  ChartOptions bad = o;
  bad.yMin = 0;
  EXPECT_FALSE(bad.isValid());
}
