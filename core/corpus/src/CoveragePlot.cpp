#include <algorithm>

#include "thead/base/Error.h"
#include "thead/corpus/Coverage.h"
#include "thead/plot/Chart.h"

namespace thead::core {

void writeCoveragePlot(const CoverageReport& report, size_t k, const std::filesystem::path& png) {
  THEAD_ASSERT(k < report.levels.size(), "level index out of range");
  ChartOptions o;
  o.title = "Corpus size versus tri-viseme coverage (level " + std::to_string(report.levels[k]) + ", " +
            std::to_string(report.classCounts[k]) + " visemes)";
  o.xLabel = "corpus size: tri-visemes in the corpus (log scale)";
  o.yLabel = "coverage relative to the largest corpus";
  o.logX = true;
  o.yMin = 0.0;
  o.yMax = 1.05;
  std::vector<ChartSeries> series;
  for (size_t c = 0; c < report.corpora.size(); ++c) {
    const auto& cc = report.corpora[c];
    if (!cc.error.empty() || cc.triVisemeTokens.empty() || cc.triVisemeTokens[k] == 0) continue;
    ChartSeries s;
    s.x = {static_cast<double>(cc.triVisemeTokens[k])};
    s.y = {report.relativeToLargest(c, k)};
    s.pointLabels = {cc.corpus.name};
    s.color = paletteColor(c);
    s.lines = false;
    series.push_back(std::move(s));
  }
  writePng(png, renderChart(o, series));
}

void writeCoverageByLevelPlot(const CoverageReport& report, const std::filesystem::path& png) {
  ChartOptions o;
  o.title = "Tri-viseme coverage by viseme grouping";
  o.xLabel = "number of visemes (viseme level)";
  o.yLabel = "fraction of all possible tri-visemes (n^3)";
  o.yMin = 0.0;
  o.yMax = 1.0;
  std::vector<ChartSeries> series;
  for (size_t c = 0; c < report.corpora.size(); ++c) {
    const auto& cc = report.corpora[c];
    if (!cc.error.empty() || cc.distinct.empty()) continue;
    ChartSeries s;
    s.name = cc.corpus.name;
    s.color = paletteColor(c);
    std::vector<size_t> order(report.levels.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return report.classCounts[a] < report.classCounts[b]; });
    for (size_t k : order) {
      s.x.push_back(report.classCounts[k]);
      s.y.push_back(report.fractionOfPossible(c, k));
    }
    series.push_back(std::move(s));
  }
  writePng(png, renderChart(o, series));
}

}  // namespace thead::core
