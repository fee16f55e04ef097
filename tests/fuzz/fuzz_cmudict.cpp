// Fuzz target: CMUdict lines. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/phonetics/Lexicon.h"

using namespace thead;

THEAD_FUZZ_TARGET(cmudict) {
  fuzz::expectClean([&] {
    const core::Lexicon lex = core::Lexicon::parseCmudict(fuzz::asText(data, size), "fuzz.dict");
    (void)core::transcribe(lex, "bob bought a big blue bag");
  });
  return 0;
}
