// The shape/texture analysis of §2.6.2 (Eq. 2-3): dark elongated elements on a face found by
// the high-pass, the structuring kernel and the max-runs threshold; the quality measure and the
// five-parameter scan; bad parameters refused.
#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "thead/analysis/ShapeFilter.h"
#include "thead/base/Error.h"

namespace thead::core {
namespace {

constexpr double kAllFound = 100.0;
constexpr double kShapeCornerPx = 2.0;  // eye corners from the shape filter's components

// A light face with dark eyes, nostrils and a mouth line: inner eye corners 40 px apart.
struct Drawn {
  cv::Mat image;
  std::vector<std::pair<std::string, glm::dvec2>> points;
};
Drawn drawnFace() {
  Drawn d;
  d.image = cv::Mat(240, 320, CV_8UC3, cv::Scalar(150, 170, 210));
  cv::RNG rng(5);
  cv::Mat noise(d.image.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  d.image += noise;
  auto dark = [&](int x0, int y0, int x1, int y1) {
    cv::rectangle(d.image, {x0, y0}, {x1, y1}, cv::Scalar(40, 40, 60), cv::FILLED);
  };
  dark(188, 97, 220, 103);   // the talent's left eye (viewer's right)
  dark(100, 97, 132, 103);   // right eye
  dark(166, 148, 173, 152);  // nostrils
  dark(147, 148, 154, 152);
  dark(128, 188, 192, 192);  // mouth line
  d.points = {{"eye-left-outer", {220, 100}},  {"eye-left-inner", {188, 100}}, {"eye-right-inner", {132, 100}},
              {"eye-right-outer", {100, 100}}, {"nostril-left", {169.5, 150}}, {"nostril-right", {150.5, 150}},
              {"mouth-left", {192, 190}},      {"mouth-right", {128, 190}}};
  return d;
}

TEST(ShapeFilter, FindsTheDarkElementsOfADrawnFace) {
  Drawn d = drawnFace();
  auto el = markedElements(d.points);
  ASSERT_EQ(el.size(), 5u);
  ShapeFilterParams p = ShapeFilterParams::forEyeDistance(56);
  ASSERT_TRUE(p.isValid());
  p.kernelW = 9, p.kernelH = 3, p.offset = 1.0;
  cv::Mat bin = shapeFilter(d.image, p);
  EXPECT_DOUBLE_EQ(shapeFilterScore(bin, el), kAllFound);
  // Only inside the region asked for.
  cv::Mat upper = shapeFilter(d.image, p, cv::Rect(0, 0, 320, 120));
  EXPECT_EQ(cv::countNonZero(upper.rowRange(120, 240)), 0);
  EXPECT_DOUBLE_EQ(shapeFilterScore(upper, el), 40.0);  // the two eyes of five elements
  // Nothing drawn: nothing of the right size where the elements were.
  cv::Mat plain(240, 320, CV_8UC3, cv::Scalar(150, 170, 210));
  EXPECT_DOUBLE_EQ(shapeFilterScore(shapeFilter(plain, p), el), 0.0);
}

TEST(ShapeFilter, TheThresholdGivesTheMostRuns) {
  // Rows of alternating bars of height 1 and 3 on 0: any threshold between 1 and 3 gives the most
  // runs (both kinds of bar), above 1 only the tall ones remain.
  cv::Mat r(4, 40, CV_32F, cv::Scalar(0));
  for (int x = 0; x < 40; x += 4) r.col(x).setTo(x % 8 == 0 ? 3.0 : 1.0);
  const double t = maxRunsThreshold(r);
  EXPECT_GE(t, 0.0);
  EXPECT_LT(t, 1.0);
}

TEST(ShapeFilter, TheScanFindsParametersThatFindEveryElement) {
  Drawn d = drawnFace();
  ShapeScan s = tuneShapeFilter({d.image}, {d.points}, 56);
  EXPECT_DOUBLE_EQ(s.bestScore, kAllFound);
  EXPECT_TRUE(s.best.isValid());
  EXPECT_FALSE(s.kernelWScan.empty());
  EXPECT_FALSE(s.offsetScan.empty());
  // No frame with its elements marked: a clear error.
  EXPECT_THROW(tuneShapeFilter({d.image}, {{{"eye-left-inner", {188, 100}}}}, 56), DataError);
}

TEST(ShapeFilter, BadParametersAreRefused) {
  ShapeFilterParams p;
  p.averageW = 1;
  std::string why;
  EXPECT_FALSE(p.isValid(&why));
  EXPECT_NE(why.find("averaging window"), std::string::npos);
  p = {};
  p.offset = 9;
  EXPECT_FALSE(p.isValid(&why));
}

}  // namespace
}  // namespace thead::core

#include "thead/analysis/FaceAnalysis.h"
#include "thead/model/GenericHead.h"

namespace thead::core {
namespace {

// A drawn face whose eyes are of the skin's colour class, only darker than the skin around
// them (the face is shaded from 0.85 to 0.45 of its colour top to bottom, the eyes at 0.75 of
// their surroundings): the colour analysis sees no eye holes and, without kernels, the shape
// filter's components give the eyes.
TEST(ShapeFilter, GivesTheEyesWhenTheColourAnalysisSeesNone) {
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar(160, 90, 40));  // blue background
  const cv::Vec3b skin(120, 160, 210);
  cv::Mat faceMask = cv::Mat::zeros(img.size(), CV_8U);
  cv::ellipse(faceMask, {160, 130}, {95, 120}, 0, 0, 360, 255, cv::FILLED);
  auto shade = [](int y) { return 0.85 - 0.4 * (y - 10) / 240.0; };
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (faceMask.at<uchar>(y, x)) {
        cv::Vec3b c;
        for (int k = 0; k < 3; ++k) c[k] = cv::saturate_cast<uchar>(skin[k] * shade(y) / 0.65);
        img.at<cv::Vec3b>(y, x) = c;
      }
  auto darken = [&](cv::Rect r, double f) {
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) {
        cv::Vec3b& c = img.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) c[k] = cv::saturate_cast<uchar>(c[k] * f);
      }
  };
  darken({188, 96, 33, 8}, 0.75);  // eyes: the talent's left (viewer's right), right
  darken({100, 96, 33, 8}, 0.75);
  cv::rectangle(img, {165, 147}, {173, 152}, cv::Scalar(20, 20, 30), cv::FILLED);  // nostrils: black holes
  cv::rectangle(img, {147, 147}, {155, 152}, cv::Scalar(20, 20, 30), cv::FILLED);
  cv::rectangle(img, {128, 184}, {192, 196}, cv::Scalar(90, 70, 170), cv::FILLED);  // lips
  cv::rectangle(img, {130, 189}, {190, 190}, cv::Scalar(30, 20, 50), cv::FILLED);   // the closed mouth's line

  AnalysisTraining t;
  for (int y = 40; y < 230; y += 6)
    for (int x = 110; x < 210; x += 6)
      if (faceMask.at<uchar>(y, x) && !(y > 90 && y < 110) && !(y > 140 && y < 200))
        t.skin.push_back(img.at<cv::Vec3b>(y, x));
  for (int x = 132; x < 188; x += 4)
    t.lips.push_back(img.at<cv::Vec3b>(186, x)), t.lips.push_back(img.at<cv::Vec3b>(194, x));
  AnalysisTraining::MarkedFrame f;
  f.image = img;
  f.points = {{"eye-left-outer", {220.5, 100}}, {"eye-left-inner", {188, 100}}, {"eye-right-inner", {132.5, 100}},
              {"eye-right-outer", {100, 100}},  {"nostril-left", {169, 149.5}}, {"nostril-right", {151, 149.5}},
              {"mouth-left", {192.5, 190}},     {"mouth-right", {128, 190}}};
  t.frames.push_back(f);
  HeadModel head = buildGenericHead();
  FaceModel model = FaceModel::train(t, head.landmarkPositions(poseFeatures()));
  ASSERT_GT(model.shapeScan.bestScore, 0);
  model.kernels.clear();  // no correlation kernels: colour and shape alone
  // The eyes are skin to the colour analysis.
  for (const auto& [x, y] : {std::pair{204, 100}, std::pair{116, 100}})
    EXPECT_TRUE(model.skin.contains(img.at<cv::Vec3b>(y, x)));
  FaceFrame out = analyzeFrame(img, model, CameraIntrinsics::talentDefault(320, 240), nullptr);
  ASSERT_TRUE(out.flags & face_flags::kShapeEyes) << "flags " << out.flags;
  for (size_t i = 0; i < 4; ++i) {
    const glm::dvec2 want = f.points[i].second;
    EXPECT_LT(glm::length(out.points[i] - want), kShapeCornerPx) << f.points[i].first;
  }
}

}  // namespace
}  // namespace thead::core
