#include "thead/speech/Markup.h"

#include <cctype>

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {

size_t countTokens(std::string_view s) { return splitWhitespace(s).size(); }

[[noreturn]] void bad(std::string_view marker, const std::string& why) {
  throw DataError("malformed marker \"" + std::string(marker) + "\": " + why);
}

std::string unstar(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '*' && s.back() == '*') s = s.substr(1, s.size() - 2);
  return std::string(trim(s));
}

}  // namespace

MarkedText parseMarkup(std::string_view text) {
  MarkedText out;
  size_t i = 0;
  while (i < text.size()) {
    size_t pause = text.find("\\!", i);
    size_t expr = text.find("Expr(", i);
    // "Expr(" must start a word, so that "MyExpr(" stays text.
    while (expr != std::string_view::npos && expr > 0 && !std::isspace(static_cast<unsigned char>(text[expr - 1])) &&
           text[expr - 1] != '.' && text[expr - 1] != ',')
      expr = text.find("Expr(", expr + 1);
    size_t at = std::min(pause, expr);
    if (at == std::string_view::npos) {
      out.text += std::string(text.substr(i));
      break;
    }
    out.text += std::string(text.substr(i, at - i));
    Marker m;
    m.tokensBefore = countTokens(out.text);
    if (at == pause) {
      // \!si=NNN
      size_t end = at + 2;
      while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
      std::string_view marker = text.substr(at, end - at);
      m.source = std::string(marker);
      if (!marker.starts_with("\\!si=")) bad(marker, "expected \\!si=MILLISECONDS");
      auto ms = parseInt(marker.substr(5));
      if (!ms) bad(marker, "the pause length must be whole milliseconds");
      if (*ms <= 0 || *ms > 60000) bad(marker, "the pause must be between 1 and 60000 ms");
      m.what = PauseMarker{Seconds(*ms / 1000.0)};
      i = end;
    } else {
      size_t close = text.find(')', at);
      if (close == std::string_view::npos)
        bad(text.substr(at, std::min<size_t>(40, text.size() - at)), "no closing parenthesis");
      std::string_view marker = text.substr(at, close + 1 - at);
      m.source = std::string(marker);
      auto fields = splitOn(marker.substr(5, marker.size() - 6), ',');
      if (fields.size() != 4) bad(marker, "expected Expr(part, name, duration_ms, intensity_percent)");
      ExpressionMarker e;
      e.part = unstar(fields[0]);
      e.name = unstar(fields[1]);
      if (e.part.empty() || e.name.empty()) bad(marker, "the part and the name must not be empty");
      auto ms = parseInt(fields[2]);
      auto pct = parseInt(fields[3]);
      if (!ms || *ms <= 0) bad(marker, "the duration must be a positive number of milliseconds");
      if (!pct || *pct < 0 || *pct > 100) bad(marker, "the intensity must be a percentage from 0 to 100");
      e.duration = Seconds(*ms / 1000.0);
      e.intensityPercent = static_cast<int>(*pct);
      m.what = e;
      i = close + 1;
    }
    out.markers.push_back(std::move(m));
    out.text += ' ';
  }
  return out;
}

std::optional<ExpressionMarker> expressionSentence(std::string_view transcript) {
  try {
    MarkedText m = parseMarkup(transcript);
    if (m.markers.size() != 1 || m.text.find_first_not_of(" \t\r\n.,;:!?") != std::string::npos) return std::nullopt;
    if (auto* e = std::get_if<ExpressionMarker>(&m.markers[0].what)) return *e;
  } catch (const DataError&) {
  }
  return std::nullopt;
}

}  // namespace thead::core
