// Image files for compositing tools: what we write is what OpenImageIO's own tools (iinfo,
// oiiotool) read, at the depth and channels asked, and reads back to the same pixels (PNG and
// TIFF unassociated, OpenEXR multiplied by the alpha, as each format defines).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/media/ImageFiles.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr float kHalfTolerance = 1.0f / 1024;  // half float's step near 1 is 1/2048
constexpr float kUInt16Tolerance = 1.0f / 65535 + 1e-6f;

/// A test picture: a colour ramp, and an alpha disc fading at its rim.
void testPicture(cv::Mat& bgr, cv::Mat& alpha) {
  bgr.create(40, 64, CV_8UC3);
  alpha.create(40, 64, CV_32F);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(4 * x), static_cast<uint8_t>(6 * y), 200);
      const double r = std::hypot(x - 32.0, y - 20.0);
      alpha.at<float>(y, x) = static_cast<float>(std::clamp((18.0 - r) / 6.0, 0.0, 1.0));
    }
}

}  // namespace

TEST(ImageFiles, RgbaFilesOpenInTheToolsAndReadBackTheSamePixels) {
  test::TempDir tmp;
  cv::Mat bgr, alpha;
  testPicture(bgr, alpha);
  for (const char* name : {"a.png", "a.tif", "a.exr"}) {
    const fs::path f = tmp.path() / name;
    writeImageFile(f, bgr, alpha, ImageDepth::UInt16);
    const auto info = test::runCommand("iinfo -v '" + f.string() + "'");
    std::printf("%s", info.output.substr(0, info.output.find('\n') + 1).c_str());
    ASSERT_EQ(info.status, 0) << info.output;
    EXPECT_NE(info.output.find("64 x   40, 4 channel"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find(std::string(name) == "a.exr" ? "half" : "uint16"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("R, G, B, A"), std::string::npos) << info.output;
    const ImageFile back = readImageFile(f);
    ASSERT_EQ(back.channels, 4);
    EXPECT_TRUE(back.hasAlpha);
    const float tol = std::string(name) == "a.exr" ? kHalfTolerance : kUInt16Tolerance;
    float worstColour = 0, worstAlpha = 0;
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x) {
        const cv::Vec4f p = back.pixels.at<cv::Vec4f>(y, x);
        const cv::Vec3b q = bgr.at<cv::Vec3b>(y, x);
        const float a = alpha.at<float>(y, x), associated = std::string(name) == "a.exr" ? a : 1.0f;
        for (int c = 0; c < 3; ++c)
          worstColour = std::max(worstColour, std::abs(p[c] - associated * q[2 - c] / 255.0f));
        worstAlpha = std::max(worstAlpha, std::abs(p[3] - a));
      }
    EXPECT_LE(worstColour, tol) << name;
    EXPECT_LE(worstAlpha, tol) << name;
  }
  // One channel (a mask), 8-bit.
  cv::Mat grey;
  alpha.convertTo(grey, CV_8U, 255.0);
  writeImageFile(tmp.path() / "m.png", grey, {}, ImageDepth::UInt8);
  const auto info = test::runCommand("oiiotool --info '" + (tmp.path() / "m.png").string() + "'");
  EXPECT_NE(info.output.find("1 channel, uint8 png"), std::string::npos) << info.output;
  EXPECT_EQ(readImageFile(tmp.path() / "m.png").channels, 1);
}

TEST(ImageFiles, BadFilesAreClearErrorsAndLeaveNothing) {
  test::TempDir tmp;
  cv::Mat bgr, alpha;
  testPicture(bgr, alpha);
  EXPECT_THROW(writeImageFile(tmp.path() / "a.jpg", bgr, alpha), DataError);
  EXPECT_THROW(writeImageFile(tmp.path() / "a.png", bgr, cv::Mat(3, 3, CV_32F)), DataError);
  test::writeBytes(tmp.path() / "file", "x");
  EXPECT_THROW(writeImageFile(tmp.path() / "file" / "x.png", bgr), IoError);  // its folder is a file
  test::writeBytes(tmp.path() / "broken.png", "\x89PNG\r\n\x1a\n not really");
  try {
    readImageFile(tmp.path() / "broken.png");
    ADD_FAILURE() << "a broken PNG was read";
  } catch (const IoError& e) {
    std::printf("%s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("broken.png"), std::string::npos);
  }
  EXPECT_THROW(readImageFile(tmp.path() / "missing.tif"), IoError);
  size_t left = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++left;
  EXPECT_EQ(left, 2u) << "only the two files we wrote";
}
