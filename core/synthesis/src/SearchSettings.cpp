#include "thead/synthesis/SearchSettings.h"

#include <cmath>
#include <fstream>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "thead-search-settings";

/// A setting that is one field of one part of SearchSettings (the selection or the transitions).
template <class Part, class T>
SearchSetting field(Part SearchSettings::*part, std::string key, std::string label, std::string unit, std::string help,
                    double min, double max, T Part::*member) {
  SearchSetting s{std::move(key),        std::move(label), std::move(unit), std::move(help), min, max,
                  std::is_integral_v<T>, nullptr,          nullptr};
  s.get = [part, member](const SearchSettings& x) { return static_cast<double>(x.*part.*member); };
  s.set = [part, member](SearchSettings& x, double v) {
    x.*part.*member = static_cast<T>(std::is_integral_v<T> ? std::lround(v) : v);
  };
  return s;
}

template <class... A>
SearchSetting selection(A&&... a) {
  return field(&SearchSettings::selection, std::forward<A>(a)...);
}

template <class... A>
SearchSetting transition(A&&... a) {
  return field(&SearchSettings::transitions, std::forward<A>(a)...);
}

std::vector<SearchSetting> makeSettings() {
  using O = SelectionOptions;
  std::vector<SearchSetting> v;
  v.push_back(selection("skip_weight", "skip weight", "",
                        "w1 of the skip cost: a repeated or skipped frame (Eq. 3-6, Fig. 3.10)", 1e-4, 10,
                        &O::skipBase));
  v.push_back(selection("skip_growth", "skip growth", "",
                        "each further frame skipped costs this many times more (Eq. 3-6)", 1.01, 100, &O::skipGrowth));
  v.push_back(selection("visual_weight", "visual weight", "",
                        "weight of the visual distance in the concatenation cost (Fig. 3.11)", 0, 100,
                        &O::visualWeight));
  v.push_back(selection("concat_weight", "concatenation weight", "", "WCC of Eq. 3-7", 0, 100, &O::concatWeight));
  v.push_back(selection("target_weight", "target weight", "", "WTC of Eq. 3-7", 0, 100, &O::targetWeight));
  v.push_back(selection("alpha", "context decay", "", "decay of the context weights (Eq. 3-1)", 0, 10, &O::alpha));
  SearchSetting context = selection("context", "context", "frames",
                                    "coarticulation context either side, nl = nr (Eq. 3-1)", 0, 100, &O::nl);
  context.set = [](SearchSettings& x, double c) { x.selection.nl = x.selection.nr = static_cast<int>(std::lround(c)); };
  v.push_back(context);
  v.push_back(selection("min_len", "beam: fewest", "candidates", "fewest candidates kept a frame (Eq. 3-3, Fig. 3.13)",
                        1, 1000, &O::minLen));
  v.push_back(selection("max_len", "beam: most", "candidates", "most candidates kept a frame (Eq. 3-3, Fig. 3.14)", 1,
                        5000, &O::maxLen));
  v.push_back(selection("min_cost", "beam: min cost", "",
                        "keep the fewest while the worst kept costs no more (Eq. 3-3)", 0, 100, &O::minCost));
  v.push_back(selection("max_cost", "beam: max cost", "", "keep the most from this cost on (Eq. 3-3)", 1e-6, 1000,
                        &O::maxCost));
  v.push_back(selection("continuations", "continuations", "paths",
                        "recorded successors of the best partial paths join the beam (beyond the thesis; 0: off)", 0,
                        1000, &O::continuations));
  v.push_back(selection("closure_penalty", "closure penalty", "",
                        "cost of an m, b, p passed with open lips (beyond the thesis; 0: off)", 0, 1e6,
                        &O::closurePenalty));
  v.push_back(
      selection("closed_mm", "closed lips", "mm", "an opening at most this is closed lips", 0, 20, &O::closedMm));
  v.push_back(selection("closed_candidates", "closed candidates", "samples",
                        "best closed samples added to the beam at a closure", 0, 1000, &O::closedCandidates));
  v.push_back(selection("trajectory_weight", "trajectory weight", "per mm",
                        "cost per mm off the context-mean opening (beyond the thesis; 0: off)", 0, 100,
                        &O::trajectoryWeight));
  v.push_back(
      selection("acoustic_neighbours", "acoustic neighbours", "frames",
                "the acoustic target from this many frames that sounded most alike (talent's audio only; 0: off)", 0,
                1000, &O::acousticNeighbours));
  v.push_back(selection("acoustic_share", "acoustic share", "", "the acoustic target's share against the context mean",
                        0, 1, &O::acousticShare));
  v.push_back(selection("acoustic_trajectory_weight", "acoustic trajectory weight", "per mm",
                        "cost per mm off the acoustic target", 0, 100, &O::acousticTrajectoryWeight));
  using T = TransitionOptions;
  v.push_back(transition("blend_min_len", "blend: shortest", "frames",
                         "frames of the shortest blend at a junction (§3.3.9; 0: none below it)", 0, 100, &T::minLen));
  v.push_back(
      transition("blend_max_len", "blend: longest", "frames", "frames of the longest blend", 0, 200, &T::maxLen));
  v.push_back(transition("blend_frames_per_distance", "blend: frames per distance", "frames",
                         "blend length per unit of visual distance at the junction", 0, 1000, &T::framesPerDistance));
  return v;
}

}  // namespace

const std::vector<SearchSetting>& searchSettings() {
  static const std::vector<SearchSetting> all = makeSettings();
  return all;
}

const SearchSetting* findSearchSetting(const std::string& key) {
  for (const auto& s : searchSettings())
    if (s.key == key) return &s;
  return nullptr;
}

void writeSearchSettings(const fs::path& file, const SearchSettings& settings) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = 1;
  nlohmann::ordered_json values = nlohmann::ordered_json::object();
  for (const auto& s : searchSettings()) {
    const double v = s.get(settings);
    if (s.integer)
      values[s.key] = static_cast<int64_t>(std::lround(v));
    else
      values[s.key] = v;
  }
  j["settings"] = values;
  std::ofstream out(file);
  if (!out) throw IoError("can't write the search settings", ErrorContext::inFile(file));
  out << j.dump(2) << "\n";
  if (!out) throw IoError("can't write the search settings", ErrorContext::inFile(file));
}

void readSearchSettings(const fs::path& file, SearchSettings& settings) {
  std::ifstream in(file);
  if (!in) throw IoError("can't read the search settings", ErrorContext::inFile(file));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("the search settings are not JSON: ") + e.what(), ErrorContext::inFile(file));
  }
  auto fail = [&](const std::string& m) { throw DataError(m, ErrorContext::inFile(file)); };
  if (!j.is_object() || !jsonFormatIs(j, kFormat))
    fail(std::string("not a search settings file (its \"format\" is not \"") + kFormat + "\")");
  if (!j.contains("settings") || !j["settings"].is_object()) fail("no \"settings\" object");
  SearchSettings read = settings;
  for (const auto& [key, value] : j["settings"].items()) {
    const SearchSetting* s = findSearchSetting(key);
    if (!s) fail("unknown setting \"" + key + "\"");
    if (!value.is_number()) fail("setting \"" + key + "\" must be a number");
    const double v = value.get<double>();
    if (!(v >= s->min && v <= s->max))
      fail("setting \"" + key + "\" is " + value.dump() + ", outside " + nlohmann::json(s->min).dump() + ".." +
           nlohmann::json(s->max).dump());
    if (s->integer && v != std::floor(v)) fail("setting \"" + key + "\" must be a whole number");
    s->set(read, v);
  }
  std::string why;
  if (!read.selection.isValid(&why)) fail("the settings do not go together: " + why);
  if (!read.transitions.isValid(&why)) fail("the settings do not go together: " + why);
  settings = read;
}

}  // namespace thead::core
