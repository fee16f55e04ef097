// Draws the cost curves of scale_bench (issue 30) with the project's chart code: one panel per
// benchmark (time per operation, ms; the open with its cache and without), the model's bytes per
// frame and the peak memory, each against the model's frames, with the goal as a red line.
//
//   scale_curves OUT.png LABEL=RESULT.json [LABEL=RESULT.json ...]
//
// RESULT.json: scale_bench --benchmark_out=RESULT.json --benchmark_out_format=json.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "thead/plot/Chart.h"

using namespace thead::core;

namespace {

struct Panel {
  std::string benchmark, title, yLabel;
  std::string counter;  ///< empty: the time per iteration (ms)
  double goalFrames = 0, goal = 0;
  std::string also = "", alsoSuffix = "";  ///< a second benchmark drawn in the same panel, its series' suffix
  bool logY = false;                       ///< y in decades: before and after orders of magnitude apart
};

const std::vector<Panel> kPanels = {
    {"BM_OpenHead", "open for synthesis (TalkingHead::open)", "ms (log)", "", 1e6, 1000, "BM_OpenHeadFromCatalog",
     ", cache off", true},
    {"BM_SelectUnits", "unit selection, 4-s sentence", "ms", "", 1e6, 5},
    {"BM_FirstFrame", "plan + first frame, 4-s sentence", "ms", "", 0, 0},
    {"BM_DiscardUndo", "scrubbing edit + its undo", "ms (log)", "", 1e6, 200, "", "", true},
    {"BM_ReviewClosures", "closure review (thead closures)", "ms", "", 0, 0},
    {"BM_OpenCatalog", "open the catalog + statistics", "ms", "", 0, 0},
    {"BM_OpenCatalog", "catalog size", "bytes per frame", "catalog_B_per_frame", 1e6, 100},
    {"BM_OpenCatalog", "model size (catalog + archives)", "bytes per frame", "model_B_per_frame", 1e6, 512},
    {"BM_FirstFrame", "peak memory of a synthesis", "MB", "peak_rss_mb", 1e6, 2048},
};

/// benchmark -> frames -> value, from one result file.
std::map<std::string, std::map<double, double>> readResult(const std::string& file, const Panel& p) {
  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in);
  std::map<std::string, std::map<double, double>> out;
  for (const auto& b : j.at("benchmarks")) {
    const std::string name = b.value("name", "");
    if (name.rfind(p.benchmark + "/", 0) != 0 || !b.contains("frames")) continue;
    double v = p.counter.empty() ? b.value("real_time", 0.0) : b.value(p.counter, -1.0);
    if (p.counter.empty() && b.value("time_unit", "ms") == "us") v /= 1000;
    if (v >= 0) out[p.benchmark][b.at("frames").get<double>()] = v;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: scale_curves OUT.png LABEL=RESULT.json [LABEL=RESULT.json ...]\n";
    return 2;
  }
  std::vector<std::pair<std::string, std::string>> inputs;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const size_t eq = a.find('=');
    inputs.emplace_back(eq == std::string::npos ? a : a.substr(0, eq), eq == std::string::npos ? a : a.substr(eq + 1));
  }
  try {
    std::vector<cv::Mat> tiles;
    for (const Panel& p : kPanels) {
      std::vector<ChartSeries> series;
      double maxX = 0;
      for (size_t k = 0; k < inputs.size(); ++k) {
        ChartSeries s;
        s.name = inputs[k].first;
        s.color = paletteColor(k + (k >= 3 ? 1 : 0));         // (not the goal's red)
        const auto result = readResult(inputs[k].second, p);  // (kept: the loop reads into it)
        for (const auto& [x, y] : result.count(p.benchmark) ? result.at(p.benchmark) : std::map<double, double>{})
          s.x.push_back(x / 1000), s.y.push_back(y), maxX = std::max(maxX, x / 1000);
        if (!s.x.empty()) series.push_back(s);
        if (p.also.empty()) continue;
        Panel other = p;
        other.benchmark = p.also;
        ChartSeries a;
        a.name = inputs[k].first + p.alsoSuffix;
        a.color = paletteColor(inputs.size() + k + (inputs.size() + k >= 3 ? 1 : 0));  // (not the goal's red)
        const auto also = readResult(inputs[k].second, other);
        for (const auto& [x, y] : also.count(p.also) ? also.at(p.also) : std::map<double, double>{})
          a.x.push_back(x / 1000), a.y.push_back(y), maxX = std::max(maxX, x / 1000);
        if (!a.x.empty()) series.push_back(a);
      }
      if (p.goal > 0) {
        ChartSeries g;
        g.name = "goal";
        g.color = {200, 30, 30};
        g.markers = false;
        g.x = {0, std::max(maxX, p.goalFrames / 1000)};
        g.y = {p.goal, p.goal};
        series.push_back(g);
      }
      ChartOptions o;
      o.width = 640, o.height = 420;
      o.title = p.title;
      o.xLabel = "model frames (thousands)";
      o.yLabel = p.yLabel;
      o.logY = p.logY;
      if (!p.logY) o.yMin = 0;
      tiles.push_back(renderChart(o, series));
    }
    std::vector<cv::Mat> rows;
    for (size_t r = 0; r < tiles.size(); r += 3) {
      cv::Mat row;
      std::vector<cv::Mat> three(tiles.begin() + static_cast<std::ptrdiff_t>(r),
                                 tiles.begin() + static_cast<std::ptrdiff_t>(std::min(r + 3, tiles.size())));
      while (three.size() < 3) three.push_back(cv::Mat(tiles[0].size(), tiles[0].type(), cv::Scalar::all(255)));
      cv::hconcat(three, row);
      rows.push_back(row);
    }
    cv::Mat all;
    cv::vconcat(rows, all);
    writePng(argv[1], all);
  } catch (const std::exception& e) {
    std::cerr << "scale_curves: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
