#pragma once
// The five-level hierarchical viseme clustering of the thesis (§2.4.4, Fig. 2.8): at level 0
// the 36 phonemes fall into 25 visemes, then 20, 18, 10 and 7. The tables are data
// (resources/phonetics/visemes.txt, compiled into the program), checked on load: every level
// partitions the 36 phonemes and merges whole classes of the level before it.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "thead/phonetics/Phoneme.h"

namespace thead::core {

/// One viseme class of one level.
struct VisemeClass {
  std::string name;              ///< "P", "SH", or the phoneme's name for single-phoneme classes
  std::vector<Phoneme> members;  ///< never silence
  std::string comment;           ///< why these phonemes look alike
};

/// A viseme as (level, class index); class index kSilenceClass is silence.
class VisemeHierarchy {
 public:
  static constexpr int kSilenceClass = -1;

  /// The project's tables (resources/phonetics/visemes.txt as built into the program).
  static const VisemeHierarchy& builtin();
  /// Parses and validates tables in the visemes.txt format. Throws DataError naming source
  /// and line.
  static VisemeHierarchy parse(std::string_view text, const std::filesystem::path& source);
  static VisemeHierarchy load(const std::filesystem::path& path);

  int levelCount() const { return static_cast<int>(levels_.size()); }
  /// Number of classes at a level, silence not counted.
  int classCount(int level) const;
  /// The class index of a phoneme at a level; kSilenceClass for silence.
  int classOf(int level, Phoneme p) const;
  const VisemeClass& visemeClass(int level, int cls) const;
  /// The class's name; "sil" for silence.
  std::string_view className(int level, Phoneme p) const;
  const std::vector<VisemeClass>& classes(int level) const;

 private:
  struct Level {
    std::vector<VisemeClass> classes;
    std::array<int, kPhonemeCount> classOf{};
  };
  std::vector<Level> levels_;
};

}  // namespace thead::core
