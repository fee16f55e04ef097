#pragma once
// Markup inside text for synthesis:
//   \!si=300                             a pause of 300 ms of silence (thesis §3.6.1)
//   Expr(part, name, duration_ms, intensity_percent)
//                                        an expression on a facial part (§3.4.6), e.g.
//                                        Expr(mouth, smile_1, 1300, 60); names may be written
//                                        between asterisks (*smile_1*) as in the thesis
// The markup is taken out of the text; each marker remembers how many whitespace-separated
// tokens of plain text come before it, so later stages can put it at the right time.

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "thead/base/Time.h"

namespace thead::core {

struct PauseMarker {
  Seconds duration{0.0};
};

struct ExpressionMarker {
  std::string part;  ///< facial part: "mouth", "eyebrows", "eyes", ...
  std::string name;  ///< expression: "smile_1"
  Seconds duration{0.0};
  int intensityPercent = 100;  ///< 0..100
};

struct Marker {
  std::variant<PauseMarker, ExpressionMarker> what;
  size_t tokensBefore = 0;  ///< plain-text tokens before the marker
  std::string source;       ///< the marker as written
};

struct MarkedText {
  std::string text;             ///< the plain text, markers removed
  std::vector<Marker> markers;  ///< in order of appearance
};

/// Splits text into plain text and markers. Throws DataError quoting a malformed marker
/// (unknown form, wrong number of fields, bad numbers, out-of-range values).
MarkedText parseMarkup(std::string_view text);

/// The expression of a sentence recorded as an expression (§3.4.6): a transcript that is one
/// Expr(...) marker and no words, e.g. "Expr(mouth, smile_1, 1500, 100)". nullopt for speech
/// (or a transcript that is not valid markup).
std::optional<ExpressionMarker> expressionSentence(std::string_view transcript);

}  // namespace thead::core
