#pragma once
// The search's tunable settings as one list and one file: every option of unit selection and of
// the junction blends a technician tunes (thesis §3.3: Eq. 3-1 .. 3-7, Fig. 3.10-3.14, and the
// constraints and targets beyond the thesis), each with its label, unit, range and default, so
// that the synthesis preview's controls, `thead synth --settings FILE`, `thead evaluate
// --settings FILE` and `thead select --settings FILE` read and write the same thing.
//
// The file (JSON): {"format": "thead-search-settings", "version": 1, "settings": {"visual_weight":
// 0.75, ...}}; a setting left out keeps its default; an unknown one, a value out of its range or
// of the wrong kind is an error naming the file and the setting.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "thead/synthesis/AnimationScript.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

/// What the search settings hold: the unit selection and the blends at its junctions.
struct SearchSettings {
  SelectionOptions selection;
  TransitionOptions transitions;
};

/// One tunable setting.
struct SearchSetting {
  std::string key;    ///< in the file: "visual_weight"
  std::string label;  ///< for people: "visual weight"
  std::string unit;   ///< "mm", "frames", "per mm", "" (a plain weight)
  std::string help;   ///< what it does, with the thesis's equation or figure
  double min = 0, max = 0;
  bool integer = false;
  std::function<double(const SearchSettings&)> get;
  std::function<void(SearchSettings&, double)> set;
  double defaultValue() const { return get(SearchSettings{}); }
};

/// Every tunable setting, in the order the preview shows them.
const std::vector<SearchSetting>& searchSettings();
/// The setting of a key, nullptr if none.
const SearchSetting* findSearchSetting(const std::string& key);

/// Writes every setting (defaults included, so the file says what was used).
void writeSearchSettings(const std::filesystem::path& file, const SearchSettings& settings);
/// Reads a settings file over `settings` (settings it leaves out keep their values). Throws
/// IoError / DataError naming the file and the setting.
void readSearchSettings(const std::filesystem::path& file, SearchSettings& settings);

}  // namespace thead::core
