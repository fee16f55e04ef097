#include "thead/corpus/Coverage.h"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {

/// Per-level sets of tri-visemes as bit tables of n^3 entries.
class TriVisemeCounter {
 public:
  TriVisemeCounter(const VisemeHierarchy& v, const std::vector<int>& levels) : v_(v), levels_(levels) {
    for (int l : levels) {
      size_t n = static_cast<size_t>(v.classCount(l));
      seen_.emplace_back(n * n * n, false);
      tokens_.push_back(0);
      distinct_.push_back(0);
    }
  }

  /// Adds the tri-visemes of a run of speech phonemes (no silence inside).
  void addRun(const std::vector<Phoneme>& run) {
    if (run.size() < 3) return;
    for (size_t k = 0; k < levels_.size(); ++k) {
      int l = levels_[k];
      size_t n = static_cast<size_t>(v_.classCount(l));
      auto& seen = seen_[k];
      for (size_t i = 0; i + 2 < run.size(); ++i) {
        size_t code = (static_cast<size_t>(v_.classOf(l, run[i])) * n + v_.classOf(l, run[i + 1])) * n +
                      v_.classOf(l, run[i + 2]);
        ++tokens_[k];
        if (!seen[code]) {
          seen[code] = true;
          ++distinct_[k];
        }
      }
    }
  }

  const std::vector<uint64_t>& tokens() const { return tokens_; }
  const std::vector<uint64_t>& distinct() const { return distinct_; }

 private:
  const VisemeHierarchy& v_;
  const std::vector<int>& levels_;
  std::vector<std::vector<bool>> seen_;
  std::vector<uint64_t> tokens_, distinct_;
};

std::vector<Phoneme> speechOnly(const Pronunciation& p) {
  std::vector<Phoneme> out;
  for (Phoneme ph : p)
    if (ph != Phoneme::Sil) out.push_back(ph);
  return out;
}

}  // namespace

CorpusSpec CorpusSpec::fromArgument(const std::string& argument, CorpusKind kind) {
  CorpusSpec spec;
  spec.kind = kind;
  auto eq = argument.find('=');
  if (eq != std::string::npos && eq > 0 && argument.find('/') > eq) {
    spec.name = argument.substr(0, eq);
    spec.path = argument.substr(eq + 1);
  } else {
    spec.path = argument;
    spec.name = spec.path.stem().string();
  }
  return spec;
}

bool CoverageOptions::isValid(const VisemeHierarchy& visemes, std::string* why) const {
  for (int l : levels)
    if (l < 0 || l >= visemes.levelCount()) {
      if (why)
        *why = "viseme level " + std::to_string(l) + " does not exist (levels are 0.." +
               std::to_string(visemes.levelCount() - 1) + ")";
      return false;
    }
  return true;
}

double CoverageReport::fractionOfPossible(size_t c, size_t k) const {
  double n = classCounts.at(k);
  return corpora.at(c).distinct.empty() ? 0.0 : static_cast<double>(corpora[c].distinct[k]) / (n * n * n);
}

double CoverageReport::relativeToLargest(size_t c, size_t k) const {
  uint64_t best = 0;
  for (const auto& cc : corpora)
    if (!cc.distinct.empty()) best = std::max(best, cc.distinct[k]);
  return best == 0 || corpora.at(c).distinct.empty() ? 0.0 : static_cast<double>(corpora[c].distinct[k]) / best;
}

std::string CoverageReport::table() const {
  std::string o;
  char buf[256];
  size_t nameWidth = 6;
  for (const auto& c : corpora) nameWidth = std::max(nameWidth, c.corpus.name.size());
  std::snprintf(buf, sizeof buf, "%-*s %9s %9s %8s %8s", static_cast<int>(nameWidth), "corpus", "lines", "words",
                "by-rule", "unknown");
  o += buf;
  for (size_t k = 0; k < levels.size(); ++k) {
    std::snprintf(buf, sizeof buf, "  L%d (n=%d)", levels[k], classCounts[k]);
    o += buf;
  }
  o += "   tri-visemes\n";
  for (size_t c = 0; c < corpora.size(); ++c) {
    const auto& cc = corpora[c];
    std::snprintf(buf, sizeof buf, "%-*s ", static_cast<int>(nameWidth), cc.corpus.name.c_str());
    o += buf;
    if (!cc.error.empty()) {
      o += "error: " + cc.error + "\n";
      continue;
    }
    std::snprintf(buf, sizeof buf, "%9llu %9llu %8llu %8llu", static_cast<unsigned long long>(cc.lines),
                  static_cast<unsigned long long>(cc.wordTokens), static_cast<unsigned long long>(cc.fallbackTokens),
                  static_cast<unsigned long long>(cc.unknownTokens));
    o += buf;
    for (size_t k = 0; k < levels.size(); ++k) {
      std::snprintf(buf, sizeof buf, "  %7.2f%% ", 100.0 * fractionOfPossible(c, k));
      o += buf;
    }
    std::snprintf(buf, sizeof buf, "   %llu",
                  static_cast<unsigned long long>(cc.triVisemeTokens.empty() ? 0 : cc.triVisemeTokens.back()));
    o += buf;
    o += "\n";
  }
  o += "(coverage = distinct tri-visemes / n^3 at each level; tri-visemes = corpus size in tri-visemes at the last "
       "level)\n";
  return o;
}

CoverageReport computeCoverage(const std::vector<CorpusSpec>& corpora, const Lexicon& lexicon,
                               const VisemeHierarchy& visemes, const CoverageOptions& options, ProgressSink& progress) {
  std::string why;
  THEAD_ASSERT(options.isValid(visemes, &why), why.c_str());
  CoverageReport report;
  report.levels = options.levels;
  if (report.levels.empty())
    for (int l = 0; l < visemes.levelCount(); ++l) report.levels.push_back(l);
  for (int l : report.levels) report.classCounts.push_back(visemes.classCount(l));

  // Total bytes, for progress.
  uint64_t totalBytes = 0, doneBytes = 0;
  for (const auto& c : corpora) {
    std::error_code ec;
    auto s = std::filesystem::file_size(c.path, ec);
    if (!ec) totalBytes += s;
  }
  for (const auto& spec : corpora) {
    CorpusCoverage cc;
    cc.corpus = spec;
    if (report.cancelled) break;
    std::string text;
    try {
      DecodedText decoded = readTextFile(spec.path);
      text = std::move(decoded.utf8);
    } catch (const Error& e) {
      cc.error = e.what();
      report.corpora.push_back(std::move(cc));
      continue;
    }
    TriVisemeCounter counter(visemes, report.levels);
    auto noteUnknown = [&](const std::string& w) {
      ++cc.unknownTokens;
      if (cc.unknownSample.size() < options.unknownSampleSize &&
          std::find(cc.unknownSample.begin(), cc.unknownSample.end(), w) == cc.unknownSample.end())
        cc.unknownSample.push_back(w);
    };
    size_t offset = 0, lineCount = 0;
    for (std::string_view line : splitLines(text)) {
      offset += line.size() + 1;
      if (++lineCount % 4096 == 0) {
        progress.report(totalBytes ? static_cast<double>(doneBytes + offset) / totalBytes : 0.0,
                        "measuring " + spec.name);
        if (progress.cancelRequested()) {
          report.cancelled = true;
          break;
        }
      }
      if (trim(line).empty()) continue;
      ++cc.lines;
      std::vector<std::string> words = tokenizeWords(line);
      if (spec.kind == CorpusKind::WordList) {
        for (const auto& w : words) {
          ++cc.wordTokens;
          const auto* prons = lexicon.find(w);
          if (!prons) {
            Transcription t = transcribe(lexicon, w);  // possessives, hyphenated words
            if (!t.unknownWords.empty() || t.pronunciations.empty()) {
              Pronunciation p = options.fallback ? options.fallback(w) : Pronunciation{};
              if (p.empty()) {
                noteUnknown(w);
                continue;
              }
              ++cc.fallbackTokens;
              counter.addRun(speechOnly(p));
              continue;
            }
            counter.addRun(speechOnly(t.pronunciations.front()));
            continue;
          }
          for (size_t p = 0; p < prons->size(); ++p) {
            counter.addRun(speechOnly((*prons)[p]));
            if (!options.allPronunciations) break;
          }
        }
      } else {
        Transcription t = transcribe(lexicon, line);
        std::vector<Phoneme> run;
        for (size_t i = 0; i < t.words.size(); ++i) {
          ++cc.wordTokens;
          if (t.pronunciations[i].empty() && options.fallback) {
            t.pronunciations[i] = options.fallback(t.words[i]);
            if (!t.pronunciations[i].empty()) ++cc.fallbackTokens;
          }
          if (t.pronunciations[i].empty()) {
            noteUnknown(t.words[i]);
            counter.addRun(run);
            run.clear();
            continue;
          }
          auto sp = speechOnly(t.pronunciations[i]);
          run.insert(run.end(), sp.begin(), sp.end());
        }
        counter.addRun(run);
      }
    }
    doneBytes += text.size();
    cc.triVisemeTokens = counter.tokens();
    cc.distinct = counter.distinct();
    report.corpora.push_back(std::move(cc));
  }
  progress.report(1.0, "done");
  return report;
}

}  // namespace thead::core
