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
  return FeatureStatistics::compute(data, bins, minClassSize).discrimination();
}

FeatureStatistics FeatureStatistics::compute(const LabelledFeatures& data, int bins, int minClassSize) {
  FeatureStatistics st;
  st.bins = bins;
  st.minClassSize = minClassSize;
  std::vector<float> all;
  for (size_t f = 0; f < data.names.size(); ++f) {
    Feature x;
    x.name = data.names[f];
    x.counts.assign(static_cast<size_t>(kPhonemeCount) * bins, 0);
    all.clear();
    for (const auto& r : data.rows)
      if (std::isfinite(r[f])) all.push_back(r[f]);
    if (!all.empty()) {  // the 1st and 99th percentiles, as phonemeHistogram
      const size_t lo = all.size() / 100, hi = all.size() - 1 - all.size() / 100;
      std::nth_element(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(lo), all.end());
      x.lo = all[lo];
      std::nth_element(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(hi), all.end());
      x.hi = all[hi];
      if (x.hi <= x.lo) x.hi = x.lo + 1e-6;
    }
    st.features.push_back(std::move(x));
  }
  for (size_t i = 0; i < data.rows.size(); ++i) st.add(data.rows[i], data.phonemes[i], +1);
  return st;
}

void FeatureStatistics::add(const std::vector<float>& row, Phoneme phoneme, int sign) {
  for (size_t f = 0; f < features.size() && f < row.size(); ++f) {
    const double v = row[f];
    if (!std::isfinite(v)) continue;
    Feature& x = features[f];
    x.n += sign, x.sum += sign * v, x.sumSq += sign * v * v;
    const double at = (v - x.lo) / (x.hi - x.lo) * bins;  // (clamped before the cast: any range)
    const int b = at >= bins ? bins - 1 : at > 0 ? static_cast<int>(at) : 0;
    x.counts[static_cast<size_t>(index(phoneme)) * bins + b] += sign;
  }
}

std::vector<FeatureDiscrimination> FeatureStatistics::discrimination() const {
  std::vector<FeatureDiscrimination> out;
  double inverseSum = 0;
  std::vector<std::vector<double>> classes;
  for (const Feature& x : features) {
    FeatureDiscrimination d;
    d.name = x.name;
    const double n = x.n;
    d.mean = n > 0 ? x.sum / n : 0;
    d.stddev = n > 1 ? std::sqrt(std::max(0.0, (x.sumSq - x.sum * x.sum / n) / (n - 1))) : 1;
    if (!(d.stddev > 1e-9)) d.stddev = 1;
    classes.clear();
    for (int p = 0; p < kPhonemeCount; ++p) {
      const int64_t* c = x.counts.data() + static_cast<size_t>(p) * bins;
      int64_t size = 0;
      for (int b = 0; b < bins; ++b) size += c[b];
      if (size < minClassSize || size <= 0) continue;
      std::vector<double> h(static_cast<size_t>(bins));
      for (int b = 0; b < bins; ++b) h[b] = static_cast<double>(c[b]) / static_cast<double>(size);
      classes.push_back(std::move(h));
    }
    double sum = 0;
    int pairs = 0;
    for (size_t a = 0; a < classes.size(); ++a)
      for (size_t c = a + 1; c < classes.size(); ++c) {
        double o = 0;
        for (int b = 0; b < bins; ++b) o += std::min(classes[a][b], classes[c][b]);
        sum += o, ++pairs;
      }
    d.overlap = pairs ? sum / pairs : 1;
    inverseSum += 1.0 / std::max(d.overlap, 1e-3);
    out.push_back(d);
  }
  for (auto& d : out) d.weight = inverseSum > 0 ? (1.0 / std::max(d.overlap, 1e-3)) * out.size() / inverseSum : 1;
  return out;
}

std::vector<float> medianOfRows(const std::vector<std::vector<float>>& rows, size_t features) {
  std::vector<float> median(features, NAN), col;
  for (size_t f = 0; f < features; ++f) {
    col.clear();
    for (const auto& r : rows)
      if (f < r.size() && std::isfinite(r[f])) col.push_back(r[f]);
    if (col.empty()) continue;
    std::nth_element(col.begin(), col.begin() + static_cast<std::ptrdiff_t>(col.size() / 2), col.end());
    median[f] = col[col.size() / 2];
  }
  return median;
}

CentreMedians centreMedians(const LabelledFeatures& data) {
  std::array<std::vector<std::pair<uint64_t, size_t>>, kPhonemeCount> byPhoneme;  // (hash, row)
  for (size_t i = 0; i < data.rows.size(); ++i)
    if (data.atCentre[i]) {
      const int64_t id = i < data.frameIds.size() ? data.frameIds[i] : static_cast<int64_t>(i);
      byPhoneme[index(data.phonemes[i])].emplace_back(centreHash(id), i);
    }
  CentreMedians m;
  std::vector<std::vector<float>> rows;
  for (int p = 0; p < kPhonemeCount; ++p) {
    auto& v = byPhoneme[p];
    if (v.size() >= static_cast<size_t>(kMaxCentreFrames)) {
      std::nth_element(v.begin(), v.begin() + kMaxCentreFrames - 1, v.end());
      v.resize(kMaxCentreFrames);
      m.threshold[p] = std::max_element(v.begin(), v.end())->first;
    }
    m.samples[p] = static_cast<int>(v.size());
    if (v.empty()) continue;
    rows.clear();
    for (const auto& [h, i] : v) rows.push_back(data.rows[i]);
    m.median[p] = medianOfRows(rows, data.names.size());
  }
  return m;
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
  return visemeDistances(centreMedians(data), weights, fallbackLevel);
}

VisemeDistanceMatrix visemeDistances(const CentreMedians& raw, const std::vector<FeatureDiscrimination>& weights,
                                     int fallbackLevel) {
  VisemeDistanceMatrix m;
  // The medians of the weighted features: w (x - mean) / sd rises with x, so it maps the raw
  // median onto theirs; a feature without a finite value weighs in at the mean (0).
  std::array<std::vector<float>, kPhonemeCount> median;
  for (int p = 0; p < kPhonemeCount; ++p) {
    m.samples[p] = raw.samples[p];
    if (raw.samples[p] <= 0 || raw.median[p].empty()) continue;
    median[p] = weightedFeatures(raw.median[p], weights);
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
