#include "thead/samples/Pca.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"

namespace thead::core {

std::vector<float> pcaInput(const cv::Mat& sample, const cv::Mat& alpha, int gridWidth, int gridHeight) {
  cv::Mat grey, small, a;
  if (sample.channels() == 3)
    cv::cvtColor(sample, grey, cv::COLOR_BGR2GRAY);
  else
    grey = sample;
  grey.convertTo(grey, CV_32F);
  if (!alpha.empty()) grey = grey.mul(alpha);
  cv::resize(grey, small, cv::Size(gridWidth, gridHeight), 0, 0, cv::INTER_AREA);
  std::vector<float> out(static_cast<size_t>(gridWidth) * gridHeight);
  for (int y = 0; y < gridHeight; ++y)
    for (int x = 0; x < gridWidth; ++x) out[static_cast<size_t>(y) * gridWidth + x] = small.at<float>(y, x);
  return out;
}

double PcaBasis::explained(int k) const {
  if (totalVariance <= 0) return 0;
  double s = 0;
  for (int i = 0; i < std::min<int>(k, static_cast<int>(eigenvalues.size())); ++i) s += eigenvalues[i];
  return s / totalVariance;
}

std::vector<float> PcaBasis::project(const std::vector<float>& input) const {
  std::vector<float> out(components.size());
  for (size_t c = 0; c < components.size(); ++c) {
    double s = 0;
    for (size_t i = 0; i < mean.size(); ++i) s += (input[i] - mean[i]) * static_cast<double>(components[c][i]);
    out[c] = static_cast<float>(s);
  }
  return out;
}

PcaBasis PcaBasis::fit(const std::vector<std::vector<float>>& data, int gridWidth, int gridHeight, double keepVariance,
                       int maxComponents) {
  const size_t n = static_cast<size_t>(gridWidth) * gridHeight;
  if (data.size() < 2) throw DataError("PCA needs at least two samples");
  for (const auto& r : data)
    if (r.size() != n) throw DataError("a PCA input has the wrong size");
  PcaBasis b;
  b.gridWidth = gridWidth, b.gridHeight = gridHeight;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  for (const auto& r : data)
    for (size_t i = 0; i < n; ++i) mean[static_cast<Eigen::Index>(i)] += r[i];
  mean /= static_cast<double>(data.size());
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  Eigen::VectorXd d(static_cast<Eigen::Index>(n));
  for (const auto& r : data) {
    for (size_t i = 0; i < n; ++i) d[static_cast<Eigen::Index>(i)] = r[i] - mean[static_cast<Eigen::Index>(i)];
    cov.selfadjointView<Eigen::Lower>().rankUpdate(d);
  }
  cov = cov.selfadjointView<Eigen::Lower>();
  cov /= static_cast<double>(data.size() - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  const Eigen::VectorXd& ev = es.eigenvalues();  // ascending
  b.totalVariance = std::max(0.0, ev.sum());
  b.mean.assign(mean.data(), mean.data() + n);
  double acc = 0;
  for (Eigen::Index k = static_cast<Eigen::Index>(n) - 1; k >= 0 && b.size() < maxComponents; --k) {
    const double lambda = std::max(0.0, ev[k]);
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(es.eigenvectors()(static_cast<Eigen::Index>(i), k));
    b.components.push_back(std::move(v));
    b.eigenvalues.push_back(lambda);
    acc += lambda;
    if (b.totalVariance > 0 && acc / b.totalVariance >= keepVariance) break;
  }
  return b;
}

cv::Mat eigenImageSheet(const PcaBasis& b, int count, int scale) {
  const int w = b.gridWidth * scale, h = b.gridHeight * scale, gap = 2;
  count = std::min(count, b.size());
  cv::Mat sheet(h, (count + 1) * (w + gap) - gap, CV_8U, cv::Scalar(255));
  auto place = [&](const std::vector<float>& v, int slot, bool signedImage) {
    cv::Mat img(b.gridHeight, b.gridWidth, CV_32F);
    float lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
    float m = std::max(std::abs(lo), std::abs(hi));
    for (int y = 0; y < b.gridHeight; ++y)
      for (int x = 0; x < b.gridWidth; ++x) {
        float q = v[static_cast<size_t>(y) * b.gridWidth + x];
        img.at<float>(y, x) =
            signedImage ? (m > 0 ? 127.5f + 127.5f * q / m : 127.5f) : (hi > lo ? 255 * (q - lo) / (hi - lo) : 0);
      }
    cv::Mat big, g8;
    cv::resize(img, big, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
    big.convertTo(g8, CV_8U);
    g8.copyTo(sheet(cv::Rect(slot * (w + gap), 0, w, h)));
  };
  place(b.mean, 0, false);
  for (int i = 0; i < count; ++i) place(b.components[i], i + 1, true);
  return sheet;
}

}  // namespace thead::core
