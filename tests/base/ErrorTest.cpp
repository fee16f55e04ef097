#include <gtest/gtest.h>

#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/base/Time.h"

using namespace thead::core;

TEST(Error, MessageCarriesFileLineAndFrame) {
  DataError e("bad label", ErrorContext{"x.phn", 12, 40});
  EXPECT_STREQ(e.what(), "x.phn:12: frame 40: bad label");
  EXPECT_EQ(e.message(), "bad label");
  EXPECT_EQ(*e.context().line, 12);
  EXPECT_STREQ(IoError("cannot open").what(), "cannot open");
}

TEST(Time, UnitsRoundTrip) {
  EXPECT_DOUBLE_EQ(fromUnits(23750, 25000.0).count(), 0.95);
  EXPECT_EQ(toUnits(Seconds(0.95), 25000.0), 23750);
  EXPECT_EQ(toUnits(fromUnits(40141, 16000.0), 16000.0), 40141);
  TimeRange r{Seconds(1.0), Seconds(2.0)};
  EXPECT_TRUE(r.contains(Seconds(1.0)));
  EXPECT_FALSE(r.contains(Seconds(2.0)));
  EXPECT_DOUBLE_EQ(r.center().count(), 1.5);
}

namespace {
struct Recorder : ProgressSink {
  std::vector<double> seen;
  void report(double f, std::string_view) override { seen.push_back(f); }
};
}  // namespace

TEST(Progress, SubProgressMapsOntoItsRange) {
  Recorder parent;
  SubProgress sub(parent, 0.5, 1.0);
  sub.report(0.0, "");
  sub.report(0.5, "");
  sub.report(2.0, "");  // clamped
  ASSERT_EQ(parent.seen.size(), 3u);
  EXPECT_DOUBLE_EQ(parent.seen[0], 0.5);
  EXPECT_DOUBLE_EQ(parent.seen[1], 0.75);
  EXPECT_DOUBLE_EQ(parent.seen[2], 1.0);
  CancellableProgress c;
  EXPECT_FALSE(c.cancelRequested());
  c.cancel();
  EXPECT_TRUE(c.cancelRequested());
}
