#include "thead/phonetics/VisemeHierarchy.h"

#include <algorithm>
#include <set>

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {

// Defined in the generated VisemeTables.cpp (the text of resources/phonetics/visemes.txt).
extern const std::string_view kBuiltinVisemeTables;

int VisemeHierarchy::classCount(int level) const { return static_cast<int>(classes(level).size()); }

const std::vector<VisemeClass>& VisemeHierarchy::classes(int level) const {
  THEAD_ASSERT(level >= 0 && level < levelCount(), "viseme level out of range");
  return levels_[level].classes;
}

int VisemeHierarchy::classOf(int level, Phoneme p) const {
  THEAD_ASSERT(level >= 0 && level < levelCount(), "viseme level out of range");
  return levels_[level].classOf[index(p)];
}

const VisemeClass& VisemeHierarchy::visemeClass(int level, int cls) const {
  const auto& c = classes(level);
  THEAD_ASSERT(cls >= 0 && cls < static_cast<int>(c.size()), "viseme class out of range");
  return c[cls];
}

std::string_view VisemeHierarchy::className(int level, Phoneme p) const {
  int c = classOf(level, p);
  return c == kSilenceClass ? std::string_view("sil") : std::string_view(visemeClass(level, c).name);
}

VisemeHierarchy VisemeHierarchy::parse(std::string_view text, const std::filesystem::path& source) {
  VisemeHierarchy h;
  std::vector<int> declared, declaredLine;
  int lineNo = 0;
  auto fail = [&](const std::string& what, int line) -> void {
    throw DataError("viseme tables: " + what, line ? ErrorContext::atLine(source, line) : ErrorContext::inFile(source));
  };
  for (std::string_view raw : splitLines(text)) {
    ++lineNo;
    std::string_view line = raw;
    std::string comment;
    if (auto hash = line.find('#'); hash != std::string_view::npos) {
      comment = std::string(trim(line.substr(hash + 1)));
      line = line.substr(0, hash);
    }
    line = trim(line);
    if (line.empty()) continue;
    auto f = splitWhitespace(line);
    if (f[0] == "level") {
      if (f.size() != 3) fail("expected \"level N COUNT\"", lineNo);
      auto n = parseInt(f[1]);
      auto count = parseInt(f[2]);
      if (!n || *n != static_cast<int64_t>(h.levels_.size()))
        fail("levels must be numbered 0, 1, 2, ... in order", lineNo);
      if (!count || *count < 1) fail("bad class count", lineNo);
      h.levels_.emplace_back();
      h.levels_.back().classOf.fill(-2);
      h.levels_.back().classOf[index(Phoneme::Sil)] = kSilenceClass;
      declared.push_back(static_cast<int>(*count));
      declaredLine.push_back(lineNo);
      continue;
    }
    if (h.levels_.empty()) fail("a class line comes before the first \"level\" line", lineNo);
    auto eq = line.find('=');
    if (eq == std::string_view::npos) fail("expected \"NAME = phonemes ...\"", lineNo);
    VisemeClass cls;
    cls.name = std::string(trim(line.substr(0, eq)));
    cls.comment = comment;
    if (cls.name.empty()) fail("class has no name", lineNo);
    Level& level = h.levels_.back();
    int ci = static_cast<int>(level.classes.size());
    for (auto name : splitWhitespace(line.substr(eq + 1))) {
      auto p = phonemeFromName(name);
      if (!p) fail("\"" + std::string(name) + "\" is not a phoneme of the thesis alphabet", lineNo);
      if (*p == Phoneme::Sil) fail("silence is always its own class; do not list it", lineNo);
      if (level.classOf[index(*p)] != -2) fail("phoneme \"" + std::string(name) + "\" is in two classes", lineNo);
      level.classOf[index(*p)] = ci;
      cls.members.push_back(*p);
    }
    if (cls.members.empty()) fail("class \"" + cls.name + "\" has no phonemes", lineNo);
    for (const auto& other : level.classes)
      if (other.name == cls.name) fail("two classes named \"" + cls.name + "\"", lineNo);
    level.classes.push_back(std::move(cls));
  }
  if (h.levels_.empty()) fail("no levels", 0);
  for (size_t l = 0; l < h.levels_.size(); ++l) {
    const Level& level = h.levels_[l];
    if (static_cast<int>(level.classes.size()) != declared[l])
      fail("level " + std::to_string(l) + " declares " + std::to_string(declared[l]) + " classes but lists " +
               std::to_string(level.classes.size()),
           declaredLine[l]);
    for (const auto& info : phonemeTable())
      if (info.phoneme != Phoneme::Sil && level.classOf[index(info.phoneme)] == -2)
        fail("level " + std::to_string(l) + " leaves out phoneme \"" + std::string(info.name) + "\"", declaredLine[l]);
    if (l == 0) continue;
    // Hierarchy: phonemes together at level l-1 stay together at level l.
    const Level& prev = h.levels_[l - 1];
    for (const auto& c : prev.classes) {
      int target = level.classOf[index(c.members.front())];
      for (Phoneme p : c.members)
        if (level.classOf[index(p)] != target)
          fail("level " + std::to_string(l) + " splits class \"" + c.name + "\" of level " + std::to_string(l - 1) +
                   " (levels must merge whole classes)",
               declaredLine[l]);
    }
  }
  return h;
}

VisemeHierarchy VisemeHierarchy::load(const std::filesystem::path& path) {
  return parse(readTextFile(path).utf8, path);
}

const VisemeHierarchy& VisemeHierarchy::builtin() {
  static const VisemeHierarchy h = parse(kBuiltinVisemeTables, "resources/phonetics/visemes.txt");
  return h;
}

}  // namespace thead::core
