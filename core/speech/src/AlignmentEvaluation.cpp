#include "thead/speech/AlignmentEvaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "thead/base/Text.h"

namespace thead::core {
namespace {

bool isBilabial(const std::string& l) { return l == "m" || l == "b" || l == "p" || l == "em"; }

/// Edit-distance alignment of two label sequences: the pairs (reference index, hypothesis
/// index) of phones matched with the same label.
std::vector<std::pair<size_t, size_t>> matchLabels(const std::vector<LabelInterval>& ref,
                                                   const std::vector<LabelInterval>& hyp) {
  size_t n = ref.size(), m = hyp.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j)
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (ref[i - 1].text == hyp[j - 1].text ? 0 : 1)});
  std::vector<std::pair<size_t, size_t>> pairs;  // matched (same label) phones
  for (size_t i = n, j = m; i > 0 && j > 0;) {
    int sub = ref[i - 1].text == hyp[j - 1].text ? 0 : 1;
    if (d[i][j] == d[i - 1][j - 1] + sub) {
      if (!sub) pairs.push_back({i - 1, j - 1});
      --i;
      --j;
    } else if (d[i][j] == d[i - 1][j] + 1) {
      --i;
    } else {
      --j;
    }
  }
  std::reverse(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace

double BoundaryStats::within(double s) const {
  if (errors.empty()) return 0.0;
  return static_cast<double>(
             std::count_if(errors.begin(), errors.end(), [&](double e) { return std::abs(e) <= s + 1e-9; })) /
         errors.size();
}

double BoundaryStats::meanAbsError() const {
  double sum = 0;
  for (double e : errors) sum += std::abs(e);
  return errors.empty() ? 0.0 : sum / errors.size();
}

double BoundaryStats::meanError() const {
  return errors.empty() ? 0.0 : std::accumulate(errors.begin(), errors.end(), 0.0) / errors.size();
}

double ClosureStats::onsetWithin(double s) const {
  if (onsetErrors.empty()) return 0.0;
  return static_cast<double>(
             std::count_if(onsetErrors.begin(), onsetErrors.end(), [&](double e) { return std::abs(e) <= s + 1e-9; })) /
         onsetErrors.size();
}

double ClosureStats::meanOnsetError() const {
  return onsetErrors.empty() ? 0.0 : std::accumulate(onsetErrors.begin(), onsetErrors.end(), 0.0) / onsetErrors.size();
}

void AlignmentEvaluation::add(const AlignmentEvaluation& o) {
  referencePhones += o.referencePhones;
  hypothesisPhones += o.hypothesisPhones;
  matchedPhones += o.matchedPhones;
  all.errors.insert(all.errors.end(), o.all.errors.begin(), o.all.errors.end());
  for (const auto& [k, v] : o.byClass)
    byClass[k].errors.insert(byClass[k].errors.end(), v.errors.begin(), v.errors.end());
  closures.reference += o.closures.reference;
  closures.found += o.closures.found;
  closures.onsetErrors.insert(closures.onsetErrors.end(), o.closures.onsetErrors.begin(), o.closures.onsetErrors.end());
}

std::string AlignmentEvaluation::report() const {
  std::string o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "phones: %d reference, %d hypothesis, %d matched\n", referencePhones, hypothesisPhones,
                matchedPhones);
  o += buf;
  auto row = [&](const std::string& name, const BoundaryStats& b) {
    std::snprintf(buf, sizeof buf, "%-14s %6zu %7.1f%% %7.1f%% %7.1f%% %8.1f %+8.1f\n", name.c_str(), b.count(),
                  100 * b.within(0.010), 100 * b.within(0.020), 100 * b.within(0.025), 1000 * b.meanAbsError(),
                  1000 * b.meanError());
    o += buf;
  };
  o += "boundaries      count  <=10ms  <=20ms  <=25ms  MAE(ms) bias(ms)\n";
  row("all", all);
  for (const auto& [k, v] : byClass) row("  " + k, v);
  std::snprintf(buf, sizeof buf,
                "bilabial closures (m b p): %d in reference, %.1f%% found, %.1f%% of onsets within 20 ms, "
                "mean onset error %+.1f ms\n",
                closures.reference, 100 * closures.foundRate(), 100 * closures.onsetWithin(0.020),
                1000 * closures.meanOnsetError());
  o += buf;
  return o;
}

std::string phoneClass(std::string_view label) {
  std::string l = toLowerAscii(label);
  if (l == "sil") return "silence";
  static const char* vowels[] = {"aa", "ae", "ah", "ao", "ax", "eh", "ih", "iy", "ow", "uh",
                                 "uw", "aw", "ay", "ey", "oy", "er", "el", "en", "em"};
  for (const char* v : vowels)
    if (l == v) return "vowel";
  static const char* stops[] = {"b", "d", "g", "p", "t", "k", "q"};
  for (const char* v : stops)
    if (l == v) return "stop";
  if (l == "m" || l == "n" || l == "ng") return "nasal";
  if (l == "ch" || l == "jh") return "affricate";
  if (l == "l" || l == "r" || l == "w" || l == "y") return "liquid-glide";
  return "fricative";
}

AlignmentEvaluation evaluateAlignment(const Tier& reference, PhoneSet refSet, const Tier& hypothesis, PhoneSet hypSet) {
  std::vector<LabelInterval> ref = toThesisPhones(reference, refSet, false).tier.intervals;
  std::vector<LabelInterval> hyp = toThesisPhones(hypothesis, hypSet, false).tier.intervals;
  AlignmentEvaluation ev;
  ev.referencePhones = static_cast<int>(ref.size());
  ev.hypothesisPhones = static_cast<int>(hyp.size());

  const std::vector<std::pair<size_t, size_t>> pairs = matchLabels(ref, hyp);
  ev.matchedPhones = static_cast<int>(pairs.size());
  for (auto [i, j] : pairs) {
    if (i == 0 || j == 0) continue;  // the start of the recording is no boundary
    double e = (hyp[j].range.begin - ref[i].range.begin).count();
    ev.all.errors.push_back(e);
    ev.byClass[phoneClass(ref[i].text)].errors.push_back(e);
  }
  // Bilabial closures.
  for (const auto& r : ref) {
    if (!isBilabial(r.text)) continue;
    ++ev.closures.reference;
    for (const auto& h : hyp) {
      if (!isBilabial(h.text) || h.range.end <= r.range.begin || h.range.begin >= r.range.end) continue;
      ++ev.closures.found;
      ev.closures.onsetErrors.push_back((h.range.begin - r.range.begin).count());
      break;
    }
  }
  return ev;
}

std::vector<std::pair<size_t, double>> matchedBoundaries(const Tier& reference, PhoneSet refSet, const Tier& decoded,
                                                         PhoneSet decodedSet) {
  std::vector<LabelInterval> ref = toThesisPhones(reference, refSet, false).tier.intervals;
  std::vector<LabelInterval> hyp = toThesisPhones(decoded, decodedSet, false).tier.intervals;
  std::vector<std::pair<size_t, double>> out;
  const auto& iv = decoded.intervals;
  size_t k = 1;
  for (auto [i, j] : matchLabels(ref, hyp)) {
    if (i == 0 || j == 0) continue;
    // The decoded interval that starts where the mapped one does (mapping may merge silences).
    const Seconds t = hyp[j].range.begin;
    while (k < iv.size() && iv[k].range.begin < t - Seconds(1e-9)) ++k;
    if (k < iv.size() && std::abs((iv[k].range.begin - t).count()) < 1e-9)
      out.push_back({k, ref[i].range.begin.count()});
  }
  return out;
}

}  // namespace thead::core
