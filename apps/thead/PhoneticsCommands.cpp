// thead phonemes | visemes | transcribe: the phoneme inventory, the viseme tables, and text
// to phonemes through the lexicon.
#include <cstdio>
#include <sstream>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/phonetics/Lexicon.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::app {
namespace {

int runPhonemes() {
  const auto& v = core::VisemeHierarchy::builtin();
  std::printf("%-4s %-10s %-16s %-38s", "name", "kind", "example", "articulation");
  for (int l = 0; l < v.levelCount(); ++l) std::printf(" L%d", l);
  std::printf("\n");
  for (const auto& p : core::phonemeTable()) {
    const char* kind = p.kind == core::PhonemeKind::Vowel       ? "vowel"
                       : p.kind == core::PhonemeKind::Consonant ? "consonant"
                                                                : "silence";
    std::printf("%-4.*s %-10s %-16.*s %-38.*s", static_cast<int>(p.name.size()), p.name.data(), kind,
                static_cast<int>(p.example.size()), p.example.data(), static_cast<int>(p.articulation.size()),
                p.articulation.data());
    for (int l = 0; l < v.levelCount(); ++l) {
      auto n = v.className(l, p.phoneme);
      std::printf(" %-3.*s", static_cast<int>(n.size()), n.data());
    }
    std::printf("\n");
  }
  std::printf("%d phonemes (diphthongs split) + silence\n", core::kSpeechPhonemeCount);
  return 0;
}

int runVisemes(const std::vector<int>& levels, const std::string& file) {
  core::VisemeHierarchy v = file.empty() ? core::VisemeHierarchy::builtin() : core::VisemeHierarchy::load(file);
  std::vector<int> ls = levels;
  if (ls.empty())
    for (int l = 0; l < v.levelCount(); ++l) ls.push_back(l);
  for (int l : ls) {
    if (l < 0 || l >= v.levelCount()) throw core::DataError("viseme level " + std::to_string(l) + " does not exist");
    std::printf("level %d: %d visemes (+ silence)\n", l, v.classCount(l));
    for (const auto& c : v.classes(l)) {
      std::string members;
      for (auto p : c.members) members += (members.empty() ? "" : " ") + std::string(core::phonemeName(p));
      std::printf("  %-3s = %-38s # %s\n", c.name.c_str(), members.c_str(), c.comment.c_str());
    }
  }
  return 0;
}

int runTranscribe(const std::string& text, const std::string& textFile, const std::string& lexiconPath, int level,
                  bool strict) {
  std::string input = text;
  if (!textFile.empty()) input = core::readTextFile(textFile).utf8;
  if (core::trim(input).empty()) throw core::DataError("nothing to transcribe: give a TEXT or --text-file");
  core::Lexicon lex = core::Lexicon::loadCmudict(lexiconPath.empty() ? core::Lexicon::defaultCmudictPath()
                                                                     : std::filesystem::path(lexiconPath));
  const auto& v = core::VisemeHierarchy::builtin();
  if (level >= v.levelCount()) throw core::DataError("--visemes level " + std::to_string(level) + " does not exist");
  core::Transcription t = core::transcribe(lex, input);
  for (size_t i = 0; i < t.words.size(); ++i) {
    std::printf("%s\t", t.words[i].c_str());
    if (t.pronunciations[i].empty()) {
      std::printf("?\n");
      continue;
    }
    std::string phones, vis;
    for (auto p : t.pronunciations[i]) {
      phones += (phones.empty() ? "" : " ") + std::string(core::phonemeName(p));
      if (level >= 0) vis += (vis.empty() ? "" : " ") + std::string(v.className(level, p));
    }
    std::printf("%s", phones.c_str());
    if (level >= 0) std::printf("\t%s", vis.c_str());
    std::printf("\n");
  }
  if (!t.unknownWords.empty()) {
    std::string list;
    for (const auto& w : t.unknownWords) list += (list.empty() ? "" : " ") + w;
    std::fprintf(stderr, "thead: %zu word(s) not in the lexicon: %s\n", t.unknownWords.size(), list.c_str());
    if (strict) return 2;
  }
  return 0;
}

}  // namespace

void addPhoneticsCommands(CLI::App& app, CommandRun& run) {
  CLI::App* p = app.add_subcommand("phonemes", "List the 36 phonemes (Fig. 2.6, diphthongs split) and their visemes");
  p->callback([&run] { run = [] { return runPhonemes(); }; });

  auto levels = std::make_shared<std::vector<int>>();
  auto file = std::make_shared<std::string>();
  CLI::App* v = app.add_subcommand("visemes", "Show the hierarchical viseme clustering (Fig. 2.8)");
  v->add_option("--level", *levels, "level(s) to show, 0-4 (default: all)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  v->add_option("--file", *file, "check and show tables from this file instead of the built-in ones");
  v->callback([levels, file, &run] { run = [levels, file] { return runVisemes(*levels, *file); }; });

  struct TArgs {
    std::string text, textFile, lexicon;
    int level = -1;
    bool strict = false;
  };
  auto ta = std::make_shared<TArgs>();
  CLI::App* t =
      app.add_subcommand("transcribe", "Text to phonemes through the CMUdict lexicon, unknown words reported");
  t->add_option("TEXT", ta->text, "text to transcribe");
  t->add_option("--text-file", ta->textFile, "read the text from a file (UTF-8 or UTF-16)");
  t->add_option("--lexicon", ta->lexicon, "CMUdict file (default: pocketsphinx-en-us's)");
  t->add_option("--visemes", ta->level, "also print the visemes of this level (0-4)");
  t->add_flag("--strict", ta->strict, "exit with status 2 when a word is not in the lexicon");
  t->callback(
      [ta, &run] { run = [ta] { return runTranscribe(ta->text, ta->textFile, ta->lexicon, ta->level, ta->strict); }; });
}

}  // namespace thead::app
