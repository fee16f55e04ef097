#include "thead/analysis/FaceTrack.h"

#include <cmath>
#include <cstdio>

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {
namespace {
const char* kFixed[] = {"frame",        "time_s",         "found",           "confidence",     "flags",
                        "rx_deg",       "ry_deg",         "rz_deg",          "tx_mm",          "ty_mm",
                        "tz_mm",        "mouth_width_px", "mouth_height_px", "mouth_width_mm", "mouth_height_mm",
                        "upper_lip_mm", "lower_lip_mm",   "eye_height_mm",   "phoneme"};
constexpr size_t kFixedCount = sizeof kFixed / sizeof kFixed[0];

std::string num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
}  // namespace

int FaceTrack::pointIndex(const std::string& name) const {
  for (size_t i = 0; i < pointNames.size(); ++i)
    if (pointNames[i] == name) return static_cast<int>(i);
  return -1;
}

void writeFaceTrackCsv(const FaceTrack& track, const std::filesystem::path& path) {
  std::string out;
  for (size_t i = 0; i < kFixedCount; ++i) out += (i ? "," : "") + std::string(kFixed[i]);
  for (const auto& n : track.pointNames) out += "," + n + "_x," + n + "_y";
  out += "\n";
  for (const auto& f : track.frames) {
    THEAD_ASSERT(f.points.size() == track.pointNames.size(), "a face frame needs one point per name");
    out += std::to_string(f.frame) + "," + num(f.time, 4) + "," + (f.found ? "1" : "0") + "," + num(f.confidence, 3) +
           "," + std::to_string(f.flags);
    for (double v : {f.pose.rotationDeg.x, f.pose.rotationDeg.y, f.pose.rotationDeg.z}) out += "," + num(v, 4);
    for (double v : {f.pose.translationMm.x, f.pose.translationMm.y, f.pose.translationMm.z}) out += "," + num(v, 3);
    for (double v : {f.mouthWidthPx, f.mouthHeightPx}) out += "," + num(v, 3);
    for (double v : {f.mouthWidthMm, f.mouthHeightMm, f.upperLipMm, f.lowerLipMm, f.eyeHeightMm})
      out += "," + num(v, 3);
    out += "," + f.phoneme;
    for (const auto& p : f.points) out += "," + num(p.x, 3) + "," + num(p.y, 3);
    out += "\n";
  }
  writeTextFile(path, out);
}

FaceTrack readFaceTrackCsv(const std::filesystem::path& path) {
  const std::string text = readTextFile(path).utf8;
  auto lines = splitLines(text);
  if (lines.empty()) throw DataError("empty face track", ErrorContext::inFile(path));
  auto header = splitOn(lines[0], ',');
  if (header.size() < kFixedCount || (header.size() - kFixedCount) % 2)
    throw DataError("not a face track CSV (unexpected header)", ErrorContext::atLine(path, 1));
  for (size_t i = 0; i < kFixedCount; ++i)
    if (header[i] != kFixed[i])
      throw DataError("not a face track CSV (column " + std::to_string(i + 1) + " is \"" + std::string(header[i]) +
                          "\", expected \"" + kFixed[i] + "\")",
                      ErrorContext::atLine(path, 1));
  FaceTrack t;
  for (size_t i = kFixedCount; i < header.size(); i += 2) {
    std::string n(header[i]);
    if (n.size() < 3 || n.substr(n.size() - 2) != "_x")
      throw DataError("point columns must come in NAME_x, NAME_y pairs", ErrorContext::atLine(path, 1));
    t.pointNames.push_back(n.substr(0, n.size() - 2));
  }
  for (size_t l = 1; l < lines.size(); ++l) {
    if (trim(lines[l]).empty()) continue;
    auto c = splitOn(lines[l], ',');
    if (c.size() != header.size())
      throw DataError("expected " + std::to_string(header.size()) + " columns, found " + std::to_string(c.size()),
                      ErrorContext::atLine(path, static_cast<int>(l + 1)));
    auto d = [&](size_t i) {
      if (c[i] == "nan" || c[i] == "-nan" || c[i].empty()) return std::nan("");  // not measured
      auto v = parseDouble(c[i]);
      if (!v)
        throw DataError("column " + std::string(header[i]) + ": not a number",
                        ErrorContext::atLine(path, static_cast<int>(l + 1)));
      return *v;
    };
    // The integer columns: whole numbers in range (a cast of NaN or 1e300 is undefined).
    auto whole = [&](size_t i, double max) {
      const double v = d(i);
      if (!(v >= 0 && v <= max && v == std::floor(v)))
        throw DataError("column " + std::string(header[i]) + ": not a whole number from 0 to " +
                            std::to_string(static_cast<long long>(max)),
                        ErrorContext::atLine(path, static_cast<int>(l + 1)));
      return v;
    };
    FaceFrame f;
    f.frame = static_cast<int64_t>(whole(0, 1e15));
    f.time = d(1);
    f.found = d(2) != 0;
    f.confidence = d(3);
    f.flags = static_cast<uint32_t>(whole(4, 4294967295.0));
    f.pose.rotationDeg = {d(5), d(6), d(7)};
    f.pose.translationMm = {d(8), d(9), d(10)};
    f.mouthWidthPx = d(11), f.mouthHeightPx = d(12);
    f.mouthWidthMm = d(13), f.mouthHeightMm = d(14), f.upperLipMm = d(15), f.lowerLipMm = d(16), f.eyeHeightMm = d(17);
    f.phoneme = std::string(c[18]);
    for (size_t i = kFixedCount; i + 1 < c.size(); i += 2) f.points.push_back({d(i), d(i + 1)});
    t.frames.push_back(std::move(f));
  }
  return t;
}

}  // namespace thead::core
