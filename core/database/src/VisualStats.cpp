#include "thead/database/VisualStats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core {

double PhonemeHistogram::overlap(size_t a, size_t c) const {
  double s = 0;
  for (int b = 0; b < bins; ++b) s += std::min(counts[a][b], counts[c][b]);
  return s;
}

std::string PhonemeHistogram::text(int width) const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "%s: %d bins from %.3g to %.3g; one row per phoneme (frames), '#' = share of the class\n",
                feature.c_str(), bins, lo, hi);
  out += line;
  const char* shades = " .:-=+*#%@";
  for (size_t c = 0; c < classes.size(); ++c) {
    double peak = *std::max_element(counts[c].begin(), counts[c].end());
    std::string bar;
    for (int b = 0; b < bins; ++b) {
      int level = peak > 0 ? static_cast<int>(std::lround(9 * counts[c][b] / peak)) : 0;
      for (int k = 0; k < std::max(1, width / bins); ++k) bar += shades[level];
    }
    std::snprintf(line, sizeof line, "%-4s %6d |%s|\n", std::string(phonemeName(classes[c])).c_str(), sizes[c],
                  bar.c_str());
    out += line;
  }
  return out;
}

PhonemeHistogram phonemeHistogram(const LabelledFeatures& data, size_t f, int bins, int minClassSize) {
  PhonemeHistogram h;
  h.feature = f < data.names.size() ? data.names[f] : "feature";
  h.bins = bins;
  std::vector<float> all;
  for (const auto& r : data.rows)
    if (std::isfinite(r[f])) all.push_back(r[f]);
  if (all.empty()) return h;
  std::sort(all.begin(), all.end());
  h.lo = all[all.size() / 100];
  h.hi = all[all.size() - 1 - all.size() / 100];
  if (h.hi <= h.lo) h.hi = h.lo + 1e-6;
  std::map<int, std::vector<double>> acc;
  std::map<int, int> n;
  for (size_t i = 0; i < data.rows.size(); ++i) {
    double v = data.rows[i][f];
    if (!std::isfinite(v)) continue;
    int b = std::clamp(static_cast<int>((v - h.lo) / (h.hi - h.lo) * bins), 0, bins - 1);
    auto& a = acc[index(data.phonemes[i])];
    if (a.empty()) a.assign(bins, 0.0);
    a[b] += 1;
    ++n[index(data.phonemes[i])];
  }
  for (auto& [p, a] : acc) {
    if (n[p] < minClassSize) continue;
    for (double& x : a) x /= n[p];
    h.classes.push_back(static_cast<Phoneme>(p));
    h.counts.push_back(a);
    h.sizes.push_back(n[p]);
  }
  return h;
}

std::vector<FeatureDiscrimination> featureDiscrimination(const LabelledFeatures& data, int bins, int minClassSize) {
  std::vector<FeatureDiscrimination> out;
  double inverseSum = 0;
  for (size_t f = 0; f < data.names.size(); ++f) {
    FeatureDiscrimination d;
    d.name = data.names[f];
    double s = 0, s2 = 0;
    int n = 0;
    for (const auto& r : data.rows)
      if (std::isfinite(r[f])) s += r[f], s2 += static_cast<double>(r[f]) * r[f], ++n;
    d.mean = n ? s / n : 0;
    d.stddev = n > 1 ? std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1))) : 1;
    if (!(d.stddev > 1e-9)) d.stddev = 1;
    PhonemeHistogram h = phonemeHistogram(data, f, bins, minClassSize);
    double sum = 0;
    int pairs = 0;
    for (size_t a = 0; a < h.classes.size(); ++a)
      for (size_t c = a + 1; c < h.classes.size(); ++c) sum += h.overlap(a, c), ++pairs;
    d.overlap = pairs ? sum / pairs : 1;
    inverseSum += 1.0 / std::max(d.overlap, 1e-3);
    out.push_back(d);
  }
  for (auto& d : out) d.weight = inverseSum > 0 ? (1.0 / std::max(d.overlap, 1e-3)) * out.size() / inverseSum : 1;
  return out;
}

std::vector<float> weightedFeatures(const std::vector<float>& row, const std::vector<FeatureDiscrimination>& w) {
  std::vector<float> out(w.size());
  for (size_t i = 0; i < w.size(); ++i) {
    double x = i < row.size() && std::isfinite(row[i]) ? row[i] : w[i].mean;
    out[i] = static_cast<float>(w[i].weight * (x - w[i].mean) / w[i].stddev);
  }
  return out;
}

VisemeDistanceMatrix visemeDistances(const LabelledFeatures& data, const std::vector<FeatureDiscrimination>& weights,
                                     int fallbackLevel) {
  VisemeDistanceMatrix m;
  std::array<std::vector<std::vector<float>>, kPhonemeCount> byPhoneme;
  for (size_t i = 0; i < data.rows.size(); ++i)
    if (data.atCentre[i]) byPhoneme[index(data.phonemes[i])].push_back(weightedFeatures(data.rows[i], weights));
  std::array<std::vector<float>, kPhonemeCount> median;
  for (int p = 0; p < kPhonemeCount; ++p) {
    auto& v = byPhoneme[p];
    m.samples[p] = static_cast<int>(v.size());
    if (v.empty()) continue;
    median[p].resize(weights.size());
    std::vector<float> col(v.size());
    for (size_t f = 0; f < weights.size(); ++f) {
      for (size_t k = 0; k < v.size(); ++k) col[k] = v[k][f];
      std::nth_element(col.begin(), col.begin() + col.size() / 2, col.end());
      median[p][f] = col[col.size() / 2];
    }
  }
  // Borrow the median of a seen phoneme of the same viseme class for unseen ones.
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  fallbackLevel = std::clamp(fallbackLevel, 0, vh.levelCount() - 1);
  std::array<int, kPhonemeCount> source{};
  for (int p = 0; p < kPhonemeCount; ++p) {
    source[p] = median[p].empty() ? -1 : p;
    if (source[p] >= 0) continue;
    for (int level = 0; level <= fallbackLevel && source[p] < 0; ++level) {
      int cls = vh.classOf(level, static_cast<Phoneme>(p));
      int best = -1;
      for (int q = 0; q < kPhonemeCount; ++q)
        if (!median[q].empty() && vh.classOf(level, static_cast<Phoneme>(q)) == cls &&
            (best < 0 || m.samples[q] > m.samples[best]))
          best = q;
      source[p] = best;
    }
  }
  float largest = 0;
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b < kPhonemeCount; ++b) {
      float d = 1;
      if (source[a] >= 0 && source[b] >= 0) {
        double s = 0;
        for (size_t f = 0; f < weights.size(); ++f) {
          double x = median[source[a]][f] - median[source[b]][f];
          s += x * x;
        }
        d = static_cast<float>(std::sqrt(s));
        largest = std::max(largest, d);
      } else {
        d = -1;  // unknown: set to the largest below
      }
      m.d[a][b] = d;
    }
  for (auto& row : m.d)
    for (float& d : row) d = d < 0 ? 1.f : (largest > 0 ? d / largest : 0.f);
  for (int a = 0; a < kPhonemeCount; ++a) m.d[a][a] = 0.f;
  return m;
}

}  // namespace thead::core
