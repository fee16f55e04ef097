#pragma once
// PCA features of normalized samples (thesis §2.6.5): the luminance of each sample, sub-sampled
// to a small grid (30 x 18 for the mouth) and weighted by the part's alpha mask so that only what
// is shown counts, stacked into a data matrix; the eigenvectors of its covariance with the largest
// eigenvalues are kept until they explain the asked share of the variance; each sample's feature
// vector is its projection on them.

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

namespace thead::core {

/// The sub-sampled, mask-weighted luminance of a sample (8-bit BGR or grey), grid row by row,
/// values 0..255.
std::vector<float> pcaInput(const cv::Mat& sample, const cv::Mat& alpha, int gridWidth, int gridHeight);

struct PcaBasis {
  int gridWidth = 0, gridHeight = 0;
  std::vector<float> mean;                     ///< gridWidth * gridHeight
  std::vector<std::vector<float>> components;  ///< unit eigenvectors, largest eigenvalue first
  std::vector<double> eigenvalues;             ///< of the kept components
  double totalVariance = 0;                    ///< sum of all eigenvalues

  int size() const { return static_cast<int>(components.size()); }
  /// The share of the variance the first k components explain.
  double explained(int k) const;
  /// The feature vector of an input (pcaInput) of the same grid.
  std::vector<float> project(const std::vector<float>& input) const;

  /// Fits the basis to the rows of data (each gridWidth * gridHeight long): as many components
  /// as keep at least keepVariance of the variance, at most maxComponents. Throws DataError with
  /// fewer than two rows or rows of the wrong size.
  static PcaBasis fit(const std::vector<std::vector<float>>& data, int gridWidth, int gridHeight,
                      double keepVariance = 0.95, int maxComponents = 40);
};

/// The first count eigen-images ("eigen-mouths", Fig. 2.28) side by side, each scaled by scale
/// and stretched to grey levels (mid grey = 0), with the mean first: 8-bit grey.
cv::Mat eigenImageSheet(const PcaBasis& basis, int count, int scale);

}  // namespace thead::core
