// A browser plays the MP4 files we write: headless Chromium loads one, reads its size and
// duration, and plays it.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "TestSupport.h"
#include "thead/media/VideoWriter.h"

using namespace thead::core;

TEST(BrowserPlayback, ChromiumPlaysOurMp4) {
  if (thead::test::runCommand("command -v chromium").status != 0)
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  thead::test::TempDir dir;
  AudioBuffer tone;
  for (int i = 0; i < 16000 * 2; ++i) tone.samples.push_back(0.2f * std::sin(2 * M_PI * 330 * i / 16000.0));
  VideoWriterOptions o;
  o.rate = FrameRate{{25, 1}};
  o.preset = "veryfast";
  VideoWriter w(dir / "clip.mp4", 320, 240, o, &tone);
  for (int i = 0; i < 50; ++i) {
    cv::Mat m(240, 320, CV_8UC3, cv::Scalar(40, 80, 160));
    cv::circle(m, {60 + 4 * i, 120}, 30, cv::Scalar(255, 255, 255), cv::FILLED);
    w.write(m);
  }
  w.finish();
  auto page = thead::test::sourceDir() / "tests/data/play-video.html";
  std::string url = "file://" + page.string() + "?src=file://" + (dir / "clip.mp4").string();
  auto r = thead::test::runCommand(
      "timeout 90 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync --user-data-dir='" +
      (dir / "profile").string() +
      "' --autoplay-policy=no-user-gesture-required --allow-file-access-from-files "
      "--virtual-time-budget=5000 --dump-dom '" +
      url + "' 2>/dev/null");
  auto at = r.output.find("<pre id=\"out\">");
  ASSERT_NE(at, std::string::npos) << r.output;
  std::string seen = r.output.substr(at + 14, r.output.find("</pre>", at) - at - 14);
  EXPECT_NE(seen.find("size 320x240 duration 2.000"), std::string::npos) << seen;
  EXPECT_NE(seen.find("played yes"), std::string::npos) << seen;
}
