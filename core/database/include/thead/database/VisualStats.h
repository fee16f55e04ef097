#pragma once
// What unit selection needs, computed from the recorded data (thesis §3.3.4-3.3.6): how well each
// visual feature tells phonemes apart (the overlap of phoneme classes along it, Fig. 3.5, giving
// its weight), and the viseme distance matrix (median weighted feature vector per phoneme at
// segment centres, Euclidean distances), so that both adapt to the talent.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "thead/phonetics/Phoneme.h"

namespace thead::core {

/// Visual feature vectors of frames with their phoneme labels.
struct LabelledFeatures {
  std::vector<std::string> names;        ///< one per feature column
  std::vector<std::vector<float>> rows;  ///< one per frame, names.size() long
  std::vector<Phoneme> phonemes;         ///< one per frame
  std::vector<char> atCentre;            ///< 1 for the frame nearest its phoneme segment's centre
  std::vector<int64_t> frameIds;         ///< the model's frame id of each row (when read from a model)
};

/// One feature's power to tell phonemes apart.
struct FeatureDiscrimination {
  std::string name;
  double overlap = 0;           ///< mean histogram overlap (0..1) over pairs of phoneme classes
  double weight = 0;            ///< proportional to 1 / overlap; the weights average 1
  double mean = 0, stddev = 1;  ///< over all frames, to standardize the feature
};

/// Histograms of one feature per phoneme class (Fig. 3.5): each class's histogram sums to 1.
struct PhonemeHistogram {
  std::string feature;
  double lo = 0, hi = 1;  ///< range of the bins (1st to 99th percentile)
  int bins = 0;
  std::vector<Phoneme> classes;
  std::vector<std::vector<double>> counts;  ///< per class, normalized
  std::vector<int> sizes;                   ///< frames per class
  /// The overlap sum_b min(h_a(b), h_c(b)) of two classes (indices into classes).
  double overlap(size_t a, size_t c) const;
  /// A text table: one line per class with its histogram drawn in characters.
  std::string text(int width = 48) const;
};

/// Histograms of feature f over the phoneme classes with at least minClassSize frames.
PhonemeHistogram phonemeHistogram(const LabelledFeatures& data, size_t feature, int bins = 24, int minClassSize = 5);

/// The discrimination of every feature (classes of at least minClassSize frames; silence
/// included as a class): FeatureStatistics::compute(data).discrimination().
std::vector<FeatureDiscrimination> featureDiscrimination(const LabelledFeatures& data, int bins = 24,
                                                         int minClassSize = 5);

/// What the feature weights come from, kept so that an edit of a few frames updates them (removes
/// the frames' old rows, adds their new ones) instead of reading the whole model: per feature the
/// count, sum and sum of squares of its finite values and its histogram per phoneme class over a
/// range fixed when the statistics were computed in full (the 1st to 99th percentile then).
struct FeatureStatistics {
  struct Feature {
    std::string name;
    double lo = 0, hi = 1;  ///< the histogram's range
    double n = 0, sum = 0, sumSq = 0;
    std::vector<int64_t> counts;  ///< [phoneme index * bins + bin]: frames of the class in the bin
  };
  int bins = 24;
  int minClassSize = 5;  ///< classes with fewer finite values are left out of the overlaps
  std::vector<Feature> features;

  /// In full, the ranges from the rows' percentiles.
  static FeatureStatistics compute(const LabelledFeatures& data, int bins = 24, int minClassSize = 5);
  /// Adds a frame's row (sign +1) or takes it away (-1); its non-finite values count nowhere.
  void add(const std::vector<float>& row, Phoneme phoneme, int sign);
  /// The weights, means and standard deviations (as featureDiscrimination).
  std::vector<FeatureDiscrimination> discrimination() const;
};

/// At most this many frames at segment centres go into a phoneme's medians: those whose frame id
/// has the smallest centreHash. Enough for a median within a few hundredths of the feature's
/// spread, and an edit of a large model reads no more (a GRID speaker's 400 sentences have at
/// most about 1,100 of a phoneme: all of them count).
inline constexpr int kMaxCentreFrames = 1200;
/// A frame id's place in that choice: a multiplicative hash to 32 bits (the catalog's index
/// centre_frames keeps the same number as its hash).
inline uint64_t centreHash(int64_t frameId) { return (static_cast<uint64_t>(frameId) * 2654435761u) & 0xffffffffu; }

/// Per phoneme, the median of each raw feature over its frames at segment centres (finite values
/// only; NaN where a feature has none; kMaxCentreFrames of them at most, chosen by centreHash of
/// frameIds, or of the row's index without them), and how many frames: what the viseme distances
/// need. The weighted features are a rising function of the raw ones, so their medians are these,
/// weighted.
struct CentreMedians {
  static constexpr uint64_t kEveryFrame = UINT64_MAX;  ///< a threshold where every centre frame counts
  std::array<std::vector<float>, kPhonemeCount> median;
  std::array<int, kPhonemeCount> samples{};
  /// The largest centreHash among a phoneme's chosen frames when it has kMaxCentreFrames or more
  /// (a frame with a larger hash, added or taken away, changes nothing), else kEveryFrame.
  std::array<uint64_t, kPhonemeCount> threshold = filled(kEveryFrame);

 private:
  static std::array<uint64_t, kPhonemeCount> filled(uint64_t v) {
    std::array<uint64_t, kPhonemeCount> a;
    a.fill(v);
    return a;
  }
};
CentreMedians centreMedians(const LabelledFeatures& data);
/// The medians of one phoneme's rows (all of them taken as its centre frames).
std::vector<float> medianOfRows(const std::vector<std::vector<float>>& rows, size_t features);

/// The talent's viseme distance matrix M of Eq. 3-2: for every phoneme (silence included) with
/// frames at segment centres, the median of their standardized, weighted feature vectors;
/// M(a, b) the Euclidean distance of the medians, divided by the largest, so 0..1. A phoneme
/// never seen takes the distances of the seen phoneme of its viseme class closest in the given
/// hierarchy level (or 1 where there is none).
struct VisemeDistanceMatrix {
  std::array<std::array<float, kPhonemeCount>, kPhonemeCount> d{};
  std::array<int, kPhonemeCount> samples{};  ///< centre frames each median came from (0: borrowed)
  float operator()(Phoneme a, Phoneme b) const { return d[index(a)][index(b)]; }
};
VisemeDistanceMatrix visemeDistances(const LabelledFeatures& data, const std::vector<FeatureDiscrimination>& weights,
                                     int fallbackLevel = 2);
/// The same from the centre frames' medians.
VisemeDistanceMatrix visemeDistances(const CentreMedians& medians, const std::vector<FeatureDiscrimination>& weights,
                                     int fallbackLevel = 2);

/// A feature vector standardized and weighted as for the distances: w_i (x_i - mean_i) / sd_i.
std::vector<float> weightedFeatures(const std::vector<float>& row, const std::vector<FeatureDiscrimination>& weights);

}  // namespace thead::core
