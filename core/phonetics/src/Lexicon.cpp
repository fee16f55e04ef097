#include "thead/phonetics/Lexicon.h"

#include <algorithm>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/phonetics/PhoneSet.h"

namespace thead::core {
namespace {

// Reads one UTF-8 code point at s[i]; returns its length (1 for bad bytes).
size_t codePoint(std::string_view s, size_t i, uint32_t& cp) {
  auto c = static_cast<unsigned char>(s[i]);
  size_t len = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 1;
  if (i + len > s.size()) len = 1;
  cp = len == 1 ? c : (c & (0x7F >> len));
  for (size_t k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
  return len;
}

bool isWordChar(uint32_t cp) {
  if (cp < 0x80) return (cp >= 'a' && cp <= 'z') || (cp >= 'A' && cp <= 'Z') || (cp >= '0' && cp <= '9');
  // Non-ASCII: letters of any script count; common punctuation and spaces do not.
  if (cp >= 0x2000 && cp <= 0x206F) return false;  // general punctuation (dashes, quotes, ...)
  if (cp == 0x00A0 || cp == 0x00AB || cp == 0x00BB || cp == 0x00BF || cp == 0x00A1 || cp == 0x3000) return false;
  return true;
}

bool isJoiner(uint32_t cp) { return cp == '\'' || cp == 0x2019 || cp == '-'; }

std::string straightenApostrophes(std::string_view w) {
  std::string out;
  for (size_t i = 0; i < w.size();) {
    uint32_t cp;
    size_t len = codePoint(w, i, cp);
    if (cp == 0x2019 || cp == 0x2018)
      out.push_back('\'');
    else
      out.append(w.substr(i, len));
    i += len;
  }
  return out;
}

}  // namespace

std::filesystem::path Lexicon::defaultCmudictPath() { return "/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict"; }

void forEachCmudictEntry(std::string_view text, const std::filesystem::path& source,
                         const std::function<void(std::string_view, const std::vector<std::string_view>&, int)>& f) {
  int lineNo = 0;
  for (std::string_view raw : splitLines(text)) {
    ++lineNo;
    std::string_view line = raw;
    if (line.starts_with(";;;")) continue;  // comments of the original CMUdict
    if (auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    auto fields = splitWhitespace(line);
    if (fields.empty()) continue;
    if (fields.size() < 2)
      throw DataError("lexicon: word \"" + std::string(fields[0]) + "\" has no phones",
                      ErrorContext::atLine(source, lineNo));
    std::string_view word = fields[0];
    if (auto paren = word.find('('); paren != std::string_view::npos && paren > 0 && word.back() == ')')
      word = word.substr(0, paren);
    std::vector<std::string_view> phones(fields.begin() + 1, fields.end());
    f(word, phones, lineNo);
  }
}

Lexicon Lexicon::parseCmudict(std::string_view text, const std::filesystem::path& source) {
  Lexicon lex;
  // CMUdict's 134k words take about 26 bytes a line; a small lexicon gets a small table.
  lex.entries_.reserve(std::min<size_t>(140000, text.size() / 20 + 16));
  forEachCmudictEntry(text, source, [&](std::string_view word, const std::vector<std::string_view>& phones, int line) {
    Pronunciation pron;
    for (std::string_view ph : phones) {
      PhoneMapping m = mapPhone(PhoneSet::Cmu, ph);
      if (!m.known())
        throw DataError("lexicon: unknown phone \"" + std::string(ph) + "\" for word \"" + std::string(word) + "\"",
                        ErrorContext::atLine(source, line));
      pron.insert(pron.end(), m.units.begin(), m.units.end());
    }
    lex.add(word, std::move(pron));
  });
  return lex;
}

Lexicon Lexicon::loadCmudict(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path))
    throw IoError("pronunciation lexicon not found (install pocketsphinx-en-us, or give the path of a CMUdict file)",
                  ErrorContext::inFile(path));
  return parseCmudict(readTextFile(path).utf8, path);
}

void Lexicon::add(std::string_view word, Pronunciation pronunciation) {
  auto& prons = entries_[normalizeWord(word)];
  if (std::find(prons.begin(), prons.end(), pronunciation) == prons.end()) prons.push_back(std::move(pronunciation));
}

const std::vector<Pronunciation>* Lexicon::find(std::string_view word) const {
  auto it = entries_.find(normalizeWord(word));
  return it == entries_.end() ? nullptr : &it->second;
}

std::string normalizeWord(std::string_view word) { return toLowerAscii(straightenApostrophes(trim(word))); }

std::vector<std::string> tokenizeWords(std::string_view s) {
  std::vector<std::string> words;
  std::string current;
  for (size_t i = 0; i < s.size();) {
    uint32_t cp;
    size_t len = codePoint(s, i, cp);
    if (isWordChar(cp)) {
      current.append(s.substr(i, len));
    } else if (isJoiner(cp) && !current.empty() && i + len < s.size()) {
      uint32_t next;
      codePoint(s, i + len, next);
      if (isWordChar(next))
        current.append(s.substr(i, len));
      else if (!current.empty()) {
        words.push_back(std::move(current));
        current.clear();
      }
    } else if (!current.empty()) {
      words.push_back(std::move(current));
      current.clear();
    }
    i += len;
  }
  if (!current.empty()) words.push_back(std::move(current));
  return words;
}

Pronunciation Transcription::phonemes() const {
  Pronunciation all;
  for (const auto& p : pronunciations) all.insert(all.end(), p.begin(), p.end());
  return all;
}

Transcription transcribe(const Lexicon& lexicon, std::string_view utf8) {
  Transcription t;
  auto unknown = [&](const std::string& w) {
    if (std::find(t.unknownWords.begin(), t.unknownWords.end(), w) == t.unknownWords.end()) t.unknownWords.push_back(w);
  };
  for (std::string& word : tokenizeWords(utf8)) {
    Pronunciation pron;
    if (const auto* prons = lexicon.find(word)) {
      pron = prons->front();
    } else {
      std::string n = normalizeWord(word);
      bool found = false;
      if (n.size() > 2 && n.ends_with("'s")) {  // possessive: word + z/s/ax z
        if (const auto* base = lexicon.find(n.substr(0, n.size() - 2))) {
          pron = base->front();
          Phoneme last = pron.empty() ? Phoneme::Sil : pron.back();
          bool sibilant = last == Phoneme::S || last == Phoneme::Z || last == Phoneme::Sh || last == Phoneme::Zh ||
                          last == Phoneme::Ch || last == Phoneme::Jh;
          bool voiceless = last == Phoneme::P || last == Phoneme::T || last == Phoneme::K || last == Phoneme::F ||
                           last == Phoneme::Th;
          if (sibilant) pron.push_back(Phoneme::Ax);
          pron.push_back(voiceless ? Phoneme::S : Phoneme::Z);
          found = true;
        }
      }
      if (!found && n.find('-') != std::string::npos) {
        found = true;
        for (auto part : splitOn(n, '-')) {
          if (part.empty()) continue;
          const auto* prons = lexicon.find(part);
          if (!prons) {
            found = false;
            break;
          }
          pron.insert(pron.end(), prons->front().begin(), prons->front().end());
        }
        if (!found) pron.clear();
      }
      if (!found) unknown(word);
    }
    t.words.push_back(std::move(word));
    t.pronunciations.push_back(std::move(pron));
  }
  return t;
}

}  // namespace thead::core
