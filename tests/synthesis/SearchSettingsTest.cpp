// The search settings file (SearchSettings.h): every setting written and read back, defaults
// kept where a file leaves a setting out, and bad files told with the file and the setting.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/synthesis/SearchSettings.h"

using namespace thead;
using namespace thead::core;

TEST(SearchSettings, EverySettingIsWrittenAndReadBack) {
  test::TempDir dir;
  SearchSettings s;
  for (const auto& p : searchSettings()) {
    EXPECT_GE(p.defaultValue(), p.min) << p.key;
    EXPECT_LE(p.defaultValue(), p.max) << p.key;
    EXPECT_FALSE(p.label.empty() || p.help.empty()) << p.key;
  }
  findSearchSetting("visual_weight")->set(s, 0.2);
  findSearchSetting("context")->set(s, 7);
  findSearchSetting("blend_max_len")->set(s, 5);
  EXPECT_EQ(s.selection.nl, 7);
  EXPECT_EQ(s.selection.nr, 7);
  writeSearchSettings(dir / "s.json", s);
  SearchSettings back;
  readSearchSettings(dir / "s.json", back);
  for (const auto& p : searchSettings()) EXPECT_DOUBLE_EQ(p.get(back), p.get(s)) << p.key;
  EXPECT_DOUBLE_EQ(back.selection.visualWeight, 0.2);
  EXPECT_EQ(back.transitions.maxLen, 5);
}

TEST(SearchSettings, ASettingLeftOutKeepsItsValue) {
  test::TempDir dir;
  std::ofstream(dir / "s.json") << R"({"format": "thead-search-settings", "version": 1, "settings": {"alpha": 0.5}})";
  SearchSettings s;
  s.selection.visualWeight = 1.5;
  readSearchSettings(dir / "s.json", s);
  EXPECT_DOUBLE_EQ(s.selection.alpha, 0.5);
  EXPECT_DOUBLE_EQ(s.selection.visualWeight, 1.5);
  EXPECT_EQ(s.selection.nl, SelectionOptions{}.nl);
}

TEST(SearchSettings, ABadFileIsToldWithItsNameAndTheSetting) {
  test::TempDir dir;
  const std::pair<const char*, const char*> cases[] = {
      {"{ not json", "not JSON"},
      {R"({"format": "other", "settings": {}})", "not a search settings file"},
      {R"({"format": "thead-search-settings"})", "settings"},
      {R"({"format": "thead-search-settings", "settings": {"visual_wieght": 1}})", "visual_wieght"},
      {R"({"format": "thead-search-settings", "settings": {"alpha": "high"}})", "alpha"},
      {R"({"format": "thead-search-settings", "settings": {"closed_mm": 50}})", "closed_mm"},
      {R"({"format": "thead-search-settings", "settings": {"context": 2.5}})", "whole"},
      {R"({"format": "thead-search-settings", "settings": {"min_len": 50, "max_len": 10}})", "go together"},
  };
  for (const auto& [text, what] : cases) {
    std::ofstream(dir / "s.json") << text;
    SearchSettings s;
    s.selection.alpha = 0.7;
    try {
      readSearchSettings(dir / "s.json", s);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const DataError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("s.json"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
    EXPECT_DOUBLE_EQ(s.selection.alpha, 0.7) << "nothing changed by a bad file: " << text;
  }
  SearchSettings none;
  EXPECT_THROW(readSearchSettings(dir / "missing.json", none), IoError);
}
