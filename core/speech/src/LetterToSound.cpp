#include "thead/speech/LetterToSound.h"

#include <cctype>
#include <mutex>

#include "thead/phonetics/PhoneSet.h"

extern "C" {
#include <flite/flite.h>
cst_lexicon* cmu_lex_init(void);
}

namespace thead::core {

std::vector<std::string> lettersToSoundCmu(const std::string& word) {
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  static cst_lexicon* lex = nullptr;
  if (!lex) {
    flite_init();
    lex = cmu_lex_init();
  }
  std::string w = normalizeWord(word);
  std::vector<std::string> pron;
  if (w.empty()) return pron;
  cst_val* phones = lex_lookup(lex, w.c_str(), nullptr, nullptr);
  for (const cst_val* v = phones; v; v = val_cdr(v)) {
    std::string ph = val_string(val_car(v));
    while (!ph.empty() && std::isdigit(static_cast<unsigned char>(ph.back()))) ph.pop_back();
    for (char& c : ph) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (ph == "AX") ph = "AH";
    if (ph == "PAU" || ph.empty()) continue;
    pron.push_back(ph);
  }
  delete_val(phones);
  return pron;
}

Pronunciation lettersToSound(const std::string& word) {
  Pronunciation out;
  for (const auto& ph : lettersToSoundCmu(word)) {
    PhoneMapping m = mapPhone(PhoneSet::Cmu, ph);
    out.insert(out.end(), m.units.begin(), m.units.end());
  }
  return out;
}

}  // namespace thead::core
