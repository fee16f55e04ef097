#pragma once
// Simple charts drawn offscreen into an image (OpenCV), for figures the CLI writes as PNG:
// axes with ticks, linear or logarithmic x and y, lines and labelled markers, a legend.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace thead::core {

struct Rgb {
  unsigned char r = 0, g = 0, b = 0;
};

/// One data series. x and y have the same length.
struct ChartSeries {
  std::string name;  ///< shown in the legend (empty: not listed)
  std::vector<double> x, y;
  std::vector<std::string> pointLabels;  ///< optional text beside each point
  Rgb color{31, 119, 180};
  bool lines = true;
  bool markers = true;
};

struct ChartOptions {
  int width = 900;   ///< pixels
  int height = 600;  ///< pixels
  std::string title;
  std::string xLabel;
  std::string yLabel;
  bool logX = false;                             ///< x axis in decades (all x must be > 0)
  bool logY = false;                             ///< y axis in decades (points at y <= 0 are left out)
  std::optional<double> xMin, xMax, yMin, yMax;  ///< axis limits; nullopt: from the data
  bool isValid(std::string* why = nullptr) const;
};

/// Draws the chart into an 8-bit BGR image of options.width x options.height.
cv::Mat renderChart(const ChartOptions& options, const std::vector<ChartSeries>& series);

/// Writes an image as PNG; throws IoError on failure.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

/// A palette of distinguishable colours for series i.
Rgb paletteColor(size_t i);

}  // namespace thead::core
