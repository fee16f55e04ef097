#include "thead/database/ClosureReview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"

namespace thead::core {

bool ClosureReviewOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(closedMm >= 0 && openMm > closedMm)) return fail("closures: 0 <= closedMm < openMm");
  if (!(searchSeconds >= 0 && searchSeconds <= 1)) return fail("closures: the search reaches 0..1 s");
  return true;
}

namespace {

double confidenceOf(double opening, const ClosureReviewOptions& o) {
  if (!std::isfinite(opening)) return NAN;
  return std::clamp((o.openMm - opening) / (o.openMm - o.closedMm), 0.0, 1.0);
}

}  // namespace

std::vector<ClosureReview> reviewClosures(const ModelDatabase& model, const ClosureReviewOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  std::vector<ClosureReview> out;
  std::map<std::string, std::vector<ModelFrame>> bySentence;
  for (auto& f : model.frames(o.sentence))
    if (!f.discarded) bySentence[f.sentence].push_back(f);
  for (const auto& [sentence, frames] : bySentence) {
    const auto segs = model.segments(sentence);
    if (frames.size() < 2) continue;
    const double dt = (frames.back().time - frames.front().time) /
                      std::max<double>(1, static_cast<double>(frames.back().frame - frames.front().frame));
    for (size_t i = 0; i < segs.size(); ++i) {
      auto p = phonemeFromName(segs[i].first);
      if (!p || !isBilabial(*p)) continue;
      ClosureReview r;
      r.sentence = sentence, r.index = static_cast<int>(i), r.phoneme = *p, r.labelled = segs[i].second;
      // The smallest opening of the frames within a range; a range shorter than a frame (a 25-ms
      // closure at 25 fps) reads the frame nearest its centre, if one is within half a frame.
      auto minIn = [&, &frames = frames](TimeRange range) {  // (clang 14 captures no structured binding)
        double m = NAN;
        const ModelFrame* nearest = nullptr;
        const double c = 0.5 * (range.begin.count() + range.end.count());
        for (const auto& f : frames) {
          if (!std::isfinite(f.openingMm)) continue;
          if (f.time >= range.begin.count() - 1e-9 && f.time < range.end.count())
            m = std::isfinite(m) ? std::min(m, f.openingMm) : f.openingMm;
          if (!nearest || std::abs(f.time - c) < std::abs(nearest->time - c)) nearest = &f;
        }
        if (!std::isfinite(m) && nearest &&
            std::abs(nearest->time - c) <= 0.5 * dt + 0.5 * range.duration().count() + 1e-9)
          m = nearest->openingMm;
        return m;
      };
      r.minOpeningMm = minIn(r.labelled);
      r.confidence = confidenceOf(r.minOpeningMm, o);
      if (!std::isfinite(r.minOpeningMm)) {  // the analysis lost these frames: nothing to judge by
        r.confidence = NAN;
        out.push_back(r);
        continue;
      }
      // The closed run nearest the label within the reach, inside the neighbours' far ends.
      const double lo =
          std::max(r.labelled.begin.count() - o.searchSeconds, i > 0 ? segs[i - 1].second.begin.count() + 0.01 : 0.0);
      const double hi = std::min(r.labelled.end.count() + o.searchSeconds,
                                 i + 1 < segs.size() ? segs[i + 1].second.end.count() - 0.01 : r.labelled.end.count());
      const double mid = 0.5 * (r.labelled.begin.count() + r.labelled.end.count());
      std::vector<const ModelFrame*> near;
      for (const auto& f : frames)
        if (f.time >= lo && f.time <= hi && std::isfinite(f.openingMm)) near.push_back(&f);
      if (near.empty()) {
        out.push_back(r);
        continue;
      }
      double least = 1e9;
      for (const auto* f : near) least = std::min(least, f->openingMm);
      const double closedAt = std::max(o.closedMm, least);  // no closed frame: the least open ones
      size_t best = 0, bestEnd = 0;
      double bestDist = 1e9;
      for (size_t a = 0; a < near.size();) {
        if (near[a]->openingMm > closedAt + 1e-9) {
          ++a;
          continue;
        }
        size_t b = a;
        while (b + 1 < near.size() && near[b + 1]->openingMm <= closedAt + 1e-9 &&
               near[b + 1]->frame == near[b]->frame + 1)
          ++b;
        const double c = 0.5 * (near[a]->time + near[b]->time);
        if (std::abs(c - mid) < bestDist) bestDist = std::abs(c - mid), best = a, bestEnd = b;
        a = b + 1;
      }
      TimeRange s{Seconds(near[best]->time - 0.5 * dt), Seconds(near[bestEnd]->time + 0.5 * dt)};
      // At least two frames long.
      if (s.duration().count() < 2 * dt - 1e-9) s.end = s.begin + Seconds(2 * dt);
      s.begin = Seconds(std::max(s.begin.count(), lo)), s.end = Seconds(std::min(s.end.count(), hi));
      if (i == 0) s.begin = r.labelled.begin;
      if (i + 1 == segs.size()) s.end = r.labelled.end;
      if (s.end > s.begin && (std::abs((s.begin - r.labelled.begin).count()) > 1e-6 ||
                              std::abs((s.end - r.labelled.end).count()) > 1e-6)) {
        r.suggested = s;
        r.suggestedConfidence = confidenceOf(minIn(s), o);
      }
      out.push_back(r);
    }
  }
  // Least confident first; those without measured frames last.
  std::stable_sort(out.begin(), out.end(), [](const ClosureReview& a, const ClosureReview& b) {
    if (std::isnan(a.confidence) != std::isnan(b.confidence)) return std::isnan(b.confidence);
    return a.confidence < b.confidence;
  });
  return out;
}

std::vector<BoundaryMove> correctionMoves(const ModelDatabase& model, const ClosureReview& r) {
  std::vector<BoundaryMove> moves;
  if (!r.suggested) return moves;
  const size_t n = model.segments(r.sentence).size();
  std::vector<BoundaryMove> begin, end;
  if (r.index > 0 && std::abs((r.suggested->begin - r.labelled.begin).count()) > 1e-6)
    begin.push_back({r.sentence, r.index - 1, r.suggested->begin});
  if (static_cast<size_t>(r.index) + 1 < n && std::abs((r.suggested->end - r.labelled.end).count()) > 1e-6)
    end.push_back({r.sentence, r.index, r.suggested->end});
  // Moving right: the end first (the next segment shrinks), then the start; moving left: the
  // start first. Either way each move stays inside its two segments.
  const bool right = r.suggested->begin > r.labelled.begin;
  auto& first = right ? end : begin;
  auto& second = right ? begin : end;
  moves.insert(moves.end(), first.begin(), first.end());
  moves.insert(moves.end(), second.begin(), second.end());
  return moves;
}

ClosureCorrectionResult applyClosureSuggestions(ModelDatabase& model, const std::vector<ClosureReview>& reviews,
                                                double confidence,
                                                const std::function<bool(const ClosureReview&)>& skip) {
  ClosureCorrectionResult r;
  std::vector<BoundaryMove> moves;
  for (const auto& review : reviews) {
    if (!review.hasSuggestion() || review.confidence >= confidence || review.suggestedConfidence < confidence) continue;
    if (skip && skip(review)) continue;
    const auto m = correctionMoves(model, review);
    if (m.empty()) continue;
    moves.insert(moves.end(), m.begin(), m.end());
    ++r.closures;
  }
  r.boundaries = moves.size();
  if (moves.empty()) return r;
  char d[120];
  std::snprintf(d, sizeof d, "closure corrections: %d closures moved onto closed lips (confidence >= %.2f)", r.closures,
                confidence);
  r.description = d;
  r.edit = model.moveBoundaries(moves, r.description);
  return r;
}

}  // namespace thead::core

namespace thead::core {

std::set<ClosureKey> readClosureRejections(const std::filesystem::path& modelDir) {
  std::set<ClosureKey> out;
  const std::filesystem::path file = modelDir / kClosureRejectionsFile;
  if (!std::filesystem::exists(file)) return out;
  const std::string what = "unreadable closure review (delete it to start afresh): ";
  try {
    const nlohmann::json j = nlohmann::json::parse(readTextFile(file).utf8);
    if (!j.is_object() || (j.contains("format") && !jsonFormatIs(j, "thead-closure-review")))
      throw DataError(what + "not a thead-closure-review file");
    if (const int version = jsonWholeOr<int>(j, "version", 1); version != 1)
      throw DataError(what + "of version " + std::to_string(version) + "; this program reads version 1");
    for (const auto& x : j.at("rejected")) {
      const int index = jsonWhole<int>(x.at("index"));
      if (index < 0) throw DataError(what + "a segment index is negative");
      out.insert({x.at("sentence").get<std::string>(), index});
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(what + e.what(), ErrorContext::inFile(file));
  } catch (const DataError& e) {
    throw DataError(e.message(), ErrorContext::inFile(file));
  }
  return out;
}

void writeClosureRejections(const std::filesystem::path& modelDir, const std::set<ClosureKey>& rejected) {
  nlohmann::json j;
  j["format"] = "thead-closure-review";
  j["version"] = 1;
  j["rejected"] = nlohmann::json::array();
  for (const auto& k : rejected) j["rejected"].push_back({{"sentence", k.sentence}, {"index", k.index}});
  writeTextFile(modelDir / kClosureRejectionsFile, j.dump(1) + "\n");
}

}  // namespace thead::core
