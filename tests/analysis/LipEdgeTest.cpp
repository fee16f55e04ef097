// The lip's outer edges and the mouth corners placed as an eye places them on a blurred frame
// (core/analysis/src/LipOpening.h: lipOuterEdge, lipLineEnd), on drawn profiles and pictures.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../../core/analysis/src/LipOpening.h"

namespace thead::core::detail {
namespace {

// A sub-pixel edge placed to this many rows (columns) of where it was drawn.
constexpr double kEdgeTolerance = 0.1;

// Redness down a midline: skin 0.30 above row `border`, lip 0.55 from it on, the step blurred
// linearly over one row (so the half-way crossing lies at border - 0.5).
std::vector<double> lowerLipProfile(int n, int lipFrom, int border) {
  std::vector<double> red(n, 0.30);
  for (int k = lipFrom; k < border; ++k) red[k] = 0.55;
  return red;
}

TEST(LipEdge, TheOuterEdgeIsHalfWayFromTheLipToTheSkin) {
  std::vector<double> red(40, 0.30);
  for (int k = 10; k <= 20; ++k) red[k] = 0.55;
  red[21] = 0.40;  // the blurred border row: 0.4 of the way from the skin to the lip
  // The lower lip from row 10 down; the colour's reach ends at 21.
  EXPECT_NEAR(lipOuterEdge(red, 10, 21, 1), 20 + (0.55 - 0.425) / (0.55 - 0.40), kEdgeTolerance);
  // The upper lip, going up from row 20 to a reach of 9.
  red[9] = 0.40;
  EXPECT_NEAR(lipOuterEdge(red, 20, 9, -1), 10 - (0.55 - 0.425) / (0.55 - 0.40), kEdgeTolerance);
}

TEST(LipEdge, AReachThatRanIntoTheShadowUnderTheLipComesBack) {
  std::vector<double> red = lowerLipProfile(40, 10, 21);
  for (int k = 21; k <= 23; ++k) red[k] = 0.36;  // the shadow: of the lip colour's box, not red
  EXPECT_NEAR(lipOuterEdge(red, 10, 23, 1), 20.5, 0.5);
  // And a reach that stopped two rows inside the lip still finds its border.
  EXPECT_NEAR(lipOuterEdge(red, 10, 18, 1), 20.5, 0.5);
}

TEST(LipEdge, AHighlightOnTheUpperLipIsLip) {
  // Rows 6-9 are lit: of the person's lip colour, lighter than the lips and the skin, and little
  // red; the upper lip's reddest rows are 10-14, the skin above (a moustache's shadow) darker.
  std::vector<double> red(30, 0.30), lum(30, 110);
  for (int k = 6; k <= 9; ++k) red[k] = 0.40, lum[k] = 130;
  for (int k = 10; k <= 14; ++k) red[k] = 0.56, lum[k] = 100;
  LipHighlight light{lum, std::vector<char>(30), 100};
  for (int k = 6; k <= 14; ++k) light.lipColour[k] = 1;
  EXPECT_NEAR(lipOuterEdge(red, 14, 6, -1, light), 5.5, kEdgeTolerance);
  // Without telling the highlight the border falls inside the lip, at its red part.
  EXPECT_NEAR(lipOuterEdge(red, 14, 6, -1), 9.5, 0.6);
}

TEST(LipEdge, NoLipOrNoSkinIsNoEdge) {
  const std::vector<double> flat(30, 0.40);
  EXPECT_TRUE(std::isnan(lipOuterEdge(flat, 5, 15, 1)));
  EXPECT_TRUE(std::isnan(lipOuterEdge(flat, 5, 15, 2)));  // a step other than +-1
  EXPECT_TRUE(std::isnan(lipOuterEdge(flat, 15, 5, 1)));  // the reach behind the start
  EXPECT_TRUE(std::isnan(lipOuterEdge({}, 0, 0, 1)));
}

// A face-coloured frame with the dark line where the lips meet from column 100 to 160 on row 50,
// its ends fading over two columns.
cv::Mat lipLine(double darkness) {
  cv::Mat bgr(100, 260, CV_8UC3, cv::Scalar(120, 150, 200));
  for (int x = 98; x <= 162; ++x) {
    const double fade = x < 100 ? (x - 97) / 3.0 : x > 160 ? (163 - x) / 3.0 : 1.0;
    for (int y = 49; y <= 51; ++y) {
      const double d = darkness * fade * (y == 50 ? 1.0 : 0.5);
      cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>(p[c] - d);
    }
  }
  return bgr;
}

TEST(LipEdge, TheCornerIsWhereTheLineBetweenTheLipsEnds) {
  const cv::Mat bgr = lipLine(90);
  // The lip colour stopped 8 px short of the line's right end: carried to it.
  const cv::Point2d right = lipLineEnd(bgr, {152, 50}, 130, 52);
  EXPECT_NEAR(right.x, 161.5, 0.6);
  EXPECT_EQ(right.y, 50);
  // The colour reached 3 px past the left end: brought back.
  EXPECT_NEAR(lipLineEnd(bgr, {95, 51}, 130, 65).x, 98.5, 0.6);
  // A line too faint to follow leaves the corner where the colour put it.
  const cv::Point2d kept = lipLineEnd(lipLine(5), {152, 50}, 130, 52);
  EXPECT_EQ(kept.x, 152);
  EXPECT_EQ(kept.y, 50);
}

}  // namespace
}  // namespace thead::core::detail
