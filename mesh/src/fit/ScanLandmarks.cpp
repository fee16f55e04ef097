// Landmark files: JSON and CSV.
#include "thead/mesh/ScanLandmarks.h"

#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"
#include "thead/mesh/ScanIo.h"

namespace thead::mesh {
namespace {

constexpr const char* kFormat = "thead-scan-landmarks";
constexpr int kVersion = 1;

std::vector<LandmarkPair> readJson(const std::string& text, const std::filesystem::path& path, LengthUnit fileUnit) {
  using core::DataError;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("not JSON: ") + e.what(), core::ErrorContext::inFile(path));
  }
  if (!core::jsonFormatIs(j, kFormat))
    throw DataError(std::string("not a landmark file (its \"format\" must be \"") + kFormat + "\")",
                    core::ErrorContext::inFile(path));
  std::vector<LandmarkPair> out;
  try {
    if (core::jsonWholeOr<int>(j, "version", kVersion) > kVersion)
      throw DataError("a landmark file of a newer version; update thead", core::ErrorContext::inFile(path));
    double k = millimetresPer(fileUnit);
    if (j.contains("units")) {
      auto u = parseUnit(j.at("units").get<std::string>());
      if (!u)
        throw DataError("unknown units \"" + j.at("units").get<std::string>() + "\" (mm, cm, m or in)",
                        core::ErrorContext::inFile(path));
      k = millimetresPer(*u);
    }
    const auto& list = j.at("landmarks");
    if (!list.is_array()) throw DataError("\"landmarks\" must be a list", core::ErrorContext::inFile(path));
    for (size_t i = 0; i < list.size(); ++i) {
      const auto& e = list[i];
      const auto& p = e.at("position");
      if (!p.is_array() || p.size() != 3)
        throw DataError("landmark " + std::to_string(i + 1) + ": \"position\" must be [x, y, z]",
                        core::ErrorContext::inFile(path));
      LandmarkPair lp{e.at("name").get<std::string>(),
                      {p[0].get<double>() * k, p[1].get<double>() * k, p[2].get<double>() * k}};
      if (!std::isfinite(lp.scan.x) || !std::isfinite(lp.scan.y) || !std::isfinite(lp.scan.z))
        throw DataError("landmark \"" + lp.name + "\": its position is not a finite point",
                        core::ErrorContext::inFile(path));
      out.push_back(lp);
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed landmark file: ") + e.what(), core::ErrorContext::inFile(path));
  }
  return out;
}

std::vector<LandmarkPair> readCsv(const std::string& text, const std::filesystem::path& path, LengthUnit fileUnit) {
  std::vector<LandmarkPair> out;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  double k = millimetresPer(fileUnit);
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind("# units:", 0) == 0) {  // as writeLandmarkPairs writes it
      const std::string u(core::trim(std::string_view(line).substr(8)));
      auto unit = parseUnit(u);
      if (!unit)
        throw core::DataError("unknown units \"" + u + "\" (mm, cm, m or in)", core::ErrorContext::atLine(path, n));
      k = millimetresPer(*unit);
      continue;
    }
    if (core::trim(line).empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    for (auto v : core::splitOn(line, ',')) f.emplace_back(core::trim(v));
    if (f.size() != 4) throw core::DataError("a line is name,x,y,z", core::ErrorContext::atLine(path, n));
    if (core::toLowerAscii(f[0]) == "name" && out.empty()) continue;  // the header
    LandmarkPair p;
    p.name = f[0];
    double v[3];
    for (int i = 0; i < 3; ++i) {
      auto d = core::parseDouble(f[size_t(i + 1)]);
      if (!d || !std::isfinite(*d))
        throw core::DataError("\"" + f[size_t(i + 1)] + "\" is not a number", core::ErrorContext::atLine(path, n));
      v[i] = *d * k;
    }
    p.scan = {v[0], v[1], v[2]};
    out.push_back(p);
  }
  return out;
}

}  // namespace

std::vector<LandmarkPair> readLandmarkPairs(const std::filesystem::path& path, LengthUnit fileUnit) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::IoError("cannot open the landmark file", core::ErrorContext::inFile(path));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string ext = core::toLowerAscii(path.extension().string());
  auto pairs = ext == ".csv" ? readCsv(text, path, fileUnit) : readJson(text, path, fileUnit);
  std::set<std::string> seen;
  for (const auto& p : pairs)
    if (!seen.insert(p.name).second)
      throw core::DataError("landmark \"" + p.name + "\" is given twice", core::ErrorContext::inFile(path));
  return pairs;
}

void writeLandmarkPairs(const std::vector<LandmarkPair>& pairs, const std::filesystem::path& path) {
  std::string ext = core::toLowerAscii(path.extension().string());
  std::ostringstream o;
  o.precision(10);
  if (ext == ".csv") {
    o << "# units: mm\nname,x,y,z\n";
    for (const auto& p : pairs) o << p.name << ',' << p.scan.x << ',' << p.scan.y << ',' << p.scan.z << '\n';
  } else {
    nlohmann::json j{{"format", kFormat}, {"version", kVersion}, {"units", "mm"}};
    j["landmarks"] = nlohmann::json::array();
    for (const auto& p : pairs)
      j["landmarks"].push_back({{"name", p.name}, {"position", {p.scan.x, p.scan.y, p.scan.z}}});
    o << j.dump(2) << '\n';
  }
  auto tmp = path;
  tmp += ".writing";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << o.str();
    f.flush();
    if (!f) throw core::IoError("cannot write the landmark file", core::ErrorContext::inFile(path));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw core::IoError("cannot put the landmark file in place: " + ec.message(), core::ErrorContext::inFile(path));
}

}  // namespace thead::mesh
