// Label files of real corpora in ../shared/data: every GRID alignment and TIMIT file reads,
// and converts through every format without losing a label.
#include <algorithm>

#include <gtest/gtest.h>

#include "LabelTestUtil.h"
#include "TestSupport.h"
#include "thead/labels/LabelFormat.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {
/// The corpus files end lines with CR LF; we write LF.
std::string withoutCr(std::string s) {
  s.erase(std::remove(s.begin(), s.end(), '\r'), s.end());
  return s;
}
}  // namespace

TEST(RealData, EveryGridAlignmentReadsAndRoundTrips) {
  THEAD_REQUIRE_SHARED_DATA(dir, "grid/s1");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".align") continue;
    ++files;
    std::string text = withoutCr(readTextFile(e.path()).utf8);
    LabelTimeline tl = readLabels(e.path());
    ASSERT_EQ(tl.tiers.size(), 1u) << e.path();
    EXPECT_EQ(formatLabels(tl, LabelFormat::GridAlign), text) << e.path();
    // through a TextGrid and back
    LabelTimeline viaTg = parseLabels(formatLabels(tl, LabelFormat::TextGridLong), "x.TextGrid");
    ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(viaTg.tiers[0], tl.tiers[0], 1e-12));
  }
  EXPECT_EQ(files, 400);
}

TEST(RealData, EveryTimitFileReadsAndRoundTrips) {
  THEAD_REQUIRE_SHARED_DATA(dir, "timit-sample");
  int files = 0, overlapped = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    auto ext = e.path().extension();
    if (ext != ".phn" && ext != ".wrd") continue;
    ++files;
    LabelReadOptions ro;
    ro.format = ext == ".phn" ? LabelFormat::TimitPhn : LabelFormat::TimitWrd;
    LabelTimeline tl = readLabels(e.path(), ro);
    std::string text = withoutCr(readTextFile(e.path()).utf8);
    LabelWriteOptions wo;
    std::string written = formatLabels(tl, *ro.format, wo);
    if (written != text) {
      // Only words that overlapped in the file (a shared phone) may differ, and only at the
      // boundary between the two.
      ASSERT_EQ(ext, ".wrd") << e.path();
      LabelTimeline again = parseLabels(written, e.path(), ro);
      ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(again.tiers[0], tl.tiers[0], 1.0 / 16000));
      ++overlapped;
    }
    LabelTimeline viaShort = parseLabels(formatLabels(tl, LabelFormat::TextGridShort), "x.TextGrid");
    ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(viaShort.tiers[0], tl.tiers[0], 1e-12));
  }
  EXPECT_EQ(files, 56);
  EXPECT_LE(overlapped, 10);
}
