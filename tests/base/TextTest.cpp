#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

using namespace thead::core;
using thead::test::TempDir;

TEST(Text, Utf8AndUtf16RoundTripIncludingSurrogates) {
  const std::string s = "a\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80z";  // a é € 😀 z
  std::u16string u = utf8ToUtf16(s);
  EXPECT_EQ(u.size(), 6u);  // the emoji takes a surrogate pair
  EXPECT_EQ(utf16ToUtf8(u), s);
}

TEST(Text, InvalidUtf8IsRejected) {
  EXPECT_FALSE(isValidUtf8("\xC3"));
  EXPECT_FALSE(isValidUtf8("\xC0\x80"));      // overlong
  EXPECT_FALSE(isValidUtf8("\xED\xA0\x80"));  // surrogate
  EXPECT_TRUE(isValidUtf8("plain ascii"));
  EXPECT_THROW(utf8ToUtf16("\xFF"), DataError);
  EXPECT_THROW(utf16ToUtf8(std::u16string(1, char16_t(0xD800))), DataError);
}

TEST(Text, ReadsEveryEncodingItWrites) {
  TempDir dir;
  const std::string s = "Z\xC3\xBCrich \xE2\x80\x9Cquoted\xE2\x80\x9D\nline 2\n";
  for (auto enc : {TextEncoding::Utf8, TextEncoding::Utf8WithBom, TextEncoding::Utf16LE, TextEncoding::Utf16BE}) {
    auto p = dir / "t.txt";
    writeTextFile(p, s, enc);
    DecodedText d = readTextFile(p);
    EXPECT_EQ(d.utf8, s);
    EXPECT_EQ(d.encoding, enc);
  }
}

TEST(Text, Utf16WithoutBomIsRecognized) {
  TempDir dir;
  thead::test::writeBytes(dir / "le.txt", std::string("h\0i\0\n\0", 6));
  EXPECT_EQ(readTextFile(dir / "le.txt").utf8, "hi\n");
}

TEST(Text, BinaryFileIsADataErrorNamingTheFile) {
  TempDir dir;
  thead::test::writeBytes(dir / "bin.dat", std::string("\x89PNG\r\n\x1a\n\xff\xfe\xfd", 11));
  try {
    readTextFile(dir / "bin.dat");
    FAIL() << "no exception";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bin.dat"), std::string::npos);
  }
}

TEST(Text, MissingFileIsAnIoError) {
  EXPECT_THROW(readTextFile("/nonexistent/file.txt"), IoError);
  EXPECT_THROW(writeTextFile("/nonexistent/dir/file.txt", "x"), IoError);
}

TEST(Text, AtomicWriteLeavesNoTemporary) {
  TempDir dir;
  writeTextFile(dir / "a.txt", "one");
  writeTextFile(dir / "a.txt", "two");
  EXPECT_EQ(readTextFile(dir / "a.txt").utf8, "two");
  EXPECT_FALSE(std::filesystem::exists(dir / "a.txt.tmp-thead"));
}

TEST(Text, SplittingAndTrimming) {
  auto lines = splitLines("a\r\nb\n\nc");
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "a");
  EXPECT_EQ(lines[2], "");
  EXPECT_EQ(lines[3], "c");
  EXPECT_EQ(splitLines("a\n").size(), 1u);
  EXPECT_EQ(splitWhitespace("  x \t y  ").size(), 2u);
  EXPECT_EQ(splitOn("a::b", ':').size(), 3u);
  EXPECT_EQ(trim("  x  "), "x");
  EXPECT_EQ(toLowerAscii("ABC\xC3\x9C"), "abc\xC3\x9C");
}

TEST(Text, StrictNumbers) {
  EXPECT_EQ(parseDouble("1.25"), 1.25);
  EXPECT_EQ(parseDouble(" -3 "), -3.0);
  EXPECT_EQ(parseDouble("+2"), 2.0);
  EXPECT_FALSE(parseDouble("1.2x"));
  EXPECT_FALSE(parseDouble(""));
  EXPECT_FALSE(parseDouble("nan"));
  EXPECT_EQ(parseInt("23750"), 23750);
  EXPECT_FALSE(parseInt("1.5"));
  EXPECT_EQ(formatSeconds(1.09), "1.09");
  EXPECT_EQ(formatSeconds(0.0), "0");
  EXPECT_EQ(formatShortest(0.1), "0.1");
  EXPECT_EQ(parseDouble(formatShortest(1.0 / 3.0)), 1.0 / 3.0);
}
