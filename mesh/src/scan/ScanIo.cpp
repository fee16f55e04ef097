// The scan readers' entry points, shared parsing helpers, units, and the PLY/OBJ writer.
#include "thead/mesh/ScanIo.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <glm/geometric.hpp>

#include "ScanParsing.h"
#include "thead/base/Text.h"

namespace thead::mesh {
namespace detail {

void ScanSource::checkCount(int64_t count, size_t minBytes, size_t bytesLeft, const std::string& what, int line) const {
  if (count < 0) failAtLine("a negative " + what + " count (" + std::to_string(count) + ")", line);
  if (static_cast<uint64_t>(count) > options->maxPoints)
    failAtLine("the file declares " + std::to_string(count) + " " + what + ", more than the " +
                   std::to_string(options->maxPoints) + " a scan may have",
               line);
  if (minBytes > 0 && static_cast<uint64_t>(count) > bytesLeft / minBytes)
    failAtLine(
        "the file declares " + std::to_string(count) + " " + what + " but is too short to hold them (truncated?)",
        line);
}

bool TextCursor::nextLine(std::string_view& line) {
  const auto& b = src_.bytes;
  if (pos_ >= b.size()) return false;
  size_t end = b.find('\n', pos_);
  if (end == std::string_view::npos) end = b.size();
  line = b.substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  last_ = line_;
  if (end < b.size()) ++line_;
  pos_ = end < b.size() ? end + 1 : end;
  return true;
}

bool TextCursor::nextToken(std::string_view& token, char commentChar) {
  const auto& b = src_.bytes;
  for (;;) {
    while (pos_ < b.size() && (b[pos_] == ' ' || b[pos_] == '\t' || b[pos_] == '\r' || b[pos_] == '\n')) {
      if (b[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= b.size()) return false;
    if (commentChar && b[pos_] == commentChar) {
      while (pos_ < b.size() && b[pos_] != '\n') ++pos_;
      continue;
    }
    break;
  }
  size_t start = pos_;
  last_ = line_;
  while (pos_ < b.size() && b[pos_] != ' ' && b[pos_] != '\t' && b[pos_] != '\r' && b[pos_] != '\n') ++pos_;
  token = b.substr(start, pos_ - start);
  return true;
}

std::string_view TextCursor::token(const char* what, char commentChar) {
  std::string_view t;
  if (!nextToken(t, commentChar))
    src_.failAtLine(std::string("the file ends where ") + what + " was expected (truncated?)", line_);
  return t;
}

double TextCursor::parseNumber(std::string_view t, const char* what) const {
  double v = 0;
  const char* first = t.data();
  const char* last = t.data() + t.size();
  if (first != last && *first == '+') ++first;
  auto [p, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || p != last || !std::isfinite(v))
    src_.failAtLine(std::string(what) + " is not a finite number: \"" + std::string(t.substr(0, 40)) + "\"", last_);
  return v;
}

int64_t TextCursor::parseInteger(std::string_view t, const char* what) const {
  int64_t v = 0;
  const char* first = t.data();
  const char* last = t.data() + t.size();
  if (first != last && *first == '+') ++first;
  auto [p, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || p != last)
    src_.failAtLine(std::string(what) + " is not an integer: \"" + std::string(t.substr(0, 40)) + "\"", last_);
  return v;
}

void splitFields(std::string_view line, std::vector<std::string_view>& out, bool lists) {
  out.clear();
  size_t i = 0;
  auto sep = [lists](char c) { return c == ' ' || c == '\t' || c == '\r' || (lists && (c == ',' || c == ';')); };
  while (i < line.size()) {
    while (i < line.size() && sep(line[i])) ++i;
    size_t s = i;
    while (i < line.size() && !sep(line[i])) ++i;
    if (i > s) out.push_back(line.substr(s, i - s));
  }
}

std::string numberText(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string lower(std::string_view s) { return core::toLowerAscii(std::string(s)); }

void addPolygon(Scan& scan, const uint32_t* c, size_t n) {
  for (size_t k = 1; k + 1 < n; ++k)
    if (c[0] != c[k] && c[k] != c[k + 1] && c[0] != c[k + 1]) scan.triangles.push_back({c[0], c[k], c[k + 1]});
}

}  // namespace detail

std::string unitName(LengthUnit u) {
  switch (u) {
    case LengthUnit::Millimetre:
      return "mm";
    case LengthUnit::Centimetre:
      return "cm";
    case LengthUnit::Metre:
      return "m";
    case LengthUnit::Inch:
      return "in";
  }
  return "mm";
}

double millimetresPer(LengthUnit u) {
  switch (u) {
    case LengthUnit::Millimetre:
      return 1.0;
    case LengthUnit::Centimetre:
      return 10.0;
    case LengthUnit::Metre:
      return 1000.0;
    case LengthUnit::Inch:
      return 25.4;
  }
  return 1.0;
}

std::optional<LengthUnit> parseUnit(const std::string& text) {
  std::string t = core::toLowerAscii(text);
  if (t == "mm" || t == "millimetre" || t == "millimetres" || t == "millimeter" || t == "millimeters")
    return LengthUnit::Millimetre;
  if (t == "cm" || t == "centimetre" || t == "centimetres" || t == "centimeter" || t == "centimeters")
    return LengthUnit::Centimetre;
  if (t == "m" || t == "metre" || t == "metres" || t == "meter" || t == "meters") return LengthUnit::Metre;
  if (t == "in" || t == "inch" || t == "inches") return LengthUnit::Inch;
  return std::nullopt;
}

LengthUnit guessUnits(double extent, std::string* reason) {
  // A scanned head (face to whole head with shoulders) is 100-600 mm across: 0.1-0.6 m, 10-60 cm.
  LengthUnit u = LengthUnit::Millimetre;
  if (extent < 3.0)
    u = LengthUnit::Metre;
  else if (extent < 80.0)
    u = LengthUnit::Centimetre;
  if (reason) {
    std::ostringstream s;
    s.precision(3);
    s << "the scan is " << extent << " units across and a head is 100-600 mm, so its units were taken as "
      << (u == LengthUnit::Metre        ? "metres"
          : u == LengthUnit::Centimetre ? "centimetres"
                                        : "millimetres")
      << " (" << extent * millimetresPer(u) << " mm); give the units if not";
    *reason = s.str();
  }
  return u;
}

std::optional<std::string> Scan::problem() const {
  const size_t n = points.size();
  if (!normals.empty() && normals.size() != n)
    return "normals: " + std::to_string(normals.size()) + " for " + std::to_string(n) + " points";
  if (!colours.empty() && colours.size() != n)
    return "colours: " + std::to_string(colours.size()) + " for " + std::to_string(n) + " points";
  if (!texcoords.empty() && texcoords.size() != n)
    return "texture coordinates: " + std::to_string(texcoords.size()) + " for " + std::to_string(n) + " points";
  for (size_t i = 0; i < n; ++i)
    if (!detail::finite3(points[i].x, points[i].y, points[i].z)) return "point " + std::to_string(i) + " is not finite";
  for (size_t t = 0; t < triangles.size(); ++t)
    for (uint32_t c : triangles[t])
      if (c >= n)
        return "triangle " + std::to_string(t) + " names point " + std::to_string(c) + " of " + std::to_string(n);
  return std::nullopt;
}

std::array<glm::vec3, 2> Scan::bounds() const {
  if (points.empty()) return {glm::vec3(0.0f), glm::vec3(0.0f)};
  glm::vec3 lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return {lo, hi};
}

std::vector<glm::vec3> Scan::vertexNormals() const {
  std::vector<glm::dvec3> acc(points.size(), glm::dvec3(0.0));
  for (const auto& t : triangles) {
    glm::dvec3 a(points[t[0]]), b(points[t[1]]), c(points[t[2]]);
    glm::dvec3 n = glm::cross(b - a, c - a);  // length = twice the area: area-weighted
    for (uint32_t k : t) acc[k] += n;
  }
  std::vector<glm::vec3> out(points.size(), glm::vec3(0.0f));
  for (size_t i = 0; i < acc.size(); ++i) {
    double l = glm::length(acc[i]);
    if (l > 0) out[i] = glm::vec3(acc[i] / l);
  }
  return out;
}

namespace {

using detail::ScanSource;

/// The format from the extension, then the first bytes (a .txt may be anything).
std::string readByFormat(const ScanSource& src, Scan& scan, size_t& dropped) {
  std::string ext = core::toLowerAscii(src.name.extension().string());
  std::string_view head = src.bytes.substr(0, 64);
  auto startsWith = [&](std::string_view p) { return head.substr(0, p.size()) == p; };
  if (ext == ".ply" || startsWith("ply\n") || startsWith("ply\r")) return detail::readPly(src, scan);
  if (ext == ".vtk" || startsWith("# vtk DataFile")) return detail::readVtk(src, scan);
  if (ext == ".pcd") return detail::readPcd(src, scan, dropped);
  if (ext == ".obj") return detail::readObj(src, scan);
  if (ext == ".off") return detail::readOff(src, scan);
  if (ext == ".stl") return detail::readStl(src, scan);
  if (ext == ".xyz" || ext == ".asc" || ext == ".pts" || ext == ".txt" || ext == ".csv")
    return detail::readXyz(src, scan);
  src.fail("unknown scan format \"" + ext +
           "\": scans are read from .ply, .obj, .off, .stl, .pcd, .xyz/.asc/.pts/.txt/.csv and .vtk files");
}

/// The texture image beside a scan: NAME.png/.jpg/.jpeg/.tif/.bmp, unless the format named one.
void findTextureBeside(const std::filesystem::path& path, Scan& scan) {
  if (!scan.texture.empty() || scan.texcoords.empty() || path.empty()) return;
  for (const char* e : {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp"}) {
    auto p = path;
    p.replace_extension(e);
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) {
      scan.texture = p;
      return;
    }
  }
}

ScanReadResult readFromSource(const ScanSource& src, const std::filesystem::path& diskPath) {
  ScanReadResult r;
  r.format = readByFormat(src, r.scan, r.droppedPoints);
  Scan& s = r.scan;
  if (s.points.empty()) src.fail("the scan has no points");
  if (auto p = s.problem()) src.fail("the scan is inconsistent: " + *p);
  auto [lo, hi] = s.bounds();
  glm::vec3 size = hi - lo;
  r.extentInFileUnits = std::max({size.x, size.y, size.z});
  if (!(r.extentInFileUnits > 0)) src.fail("all the scan's points are at one place");
  if (src.options->units) {
    r.units = *src.options->units;
    r.unitsReason = "the units were given as " + unitName(r.units);
  } else {
    r.units = guessUnits(r.extentInFileUnits, &r.unitsReason);
    r.unitsGuessed = true;
  }
  const float k = static_cast<float>(millimetresPer(r.units));
  if (k != 1.0f)
    for (auto& p : s.points) p *= k;
  if (!diskPath.empty()) {
    if (!s.texture.empty() && s.texture.is_relative()) s.texture = diskPath.parent_path() / s.texture;
    findTextureBeside(diskPath, s);
  }
  if (src.progress) src.progress->report(1.0, "reading the scan");
  return r;
}

}  // namespace

ScanReadResult readScanFromMemory(const std::string& bytes, const std::filesystem::path& name,
                                  const ScanReadOptions& options, core::ProgressSink* progress) {
  THEAD_ASSERT(options.isValid(), "invalid ScanReadOptions");
  ScanSource src{bytes, name, &options, progress};
  return readFromSource(src, {});
}

ScanReadResult readScan(const std::filesystem::path& path, const ScanReadOptions& options,
                        core::ProgressSink* progress) {
  THEAD_ASSERT(options.isValid(), "invalid ScanReadOptions");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw core::IoError("scan file not found", core::ErrorContext::inFile(path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::IoError("cannot open the scan file", core::ErrorContext::inFile(path));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw core::IoError("cannot read the scan file", core::ErrorContext::inFile(path));
  if (progress) progress->report(0.0, "reading the scan");
  ScanSource src{bytes, path, &options, progress};
  return readFromSource(src, path);
}

namespace {

void writePly(const Scan& s, std::ostream& o, bool ascii) {
  o << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\ncomment units mm\n";
  if (!s.texture.empty()) o << "comment TextureFile " << s.texture.filename().string() << "\n";
  o << "element vertex " << s.points.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (!s.normals.empty()) o << "property float nx\nproperty float ny\nproperty float nz\n";
  if (!s.colours.empty()) o << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (!s.texcoords.empty()) o << "property float s\nproperty float t\n";
  if (!s.triangles.empty()) o << "element face " << s.triangles.size() << "\nproperty list uchar int vertex_indices\n";
  o << "end_header\n";
  auto put = [&](auto v) {
    if (ascii)
      o << +v << ' ';
    else
      o.write(reinterpret_cast<const char*>(&v), sizeof v);  // little-endian hosts only (x86, arm)
  };
  for (size_t i = 0; i < s.points.size(); ++i) {
    put(s.points[i].x), put(s.points[i].y), put(s.points[i].z);
    if (!s.normals.empty()) put(s.normals[i].x), put(s.normals[i].y), put(s.normals[i].z);
    if (!s.colours.empty()) put(s.colours[i][0]), put(s.colours[i][1]), put(s.colours[i][2]);
    if (!s.texcoords.empty()) put(s.texcoords[i].x), put(s.texcoords[i].y);
    if (ascii) o << '\n';
  }
  for (const auto& t : s.triangles) {
    put(uint8_t(3));
    put(int32_t(t[0])), put(int32_t(t[1])), put(int32_t(t[2]));
    if (ascii) o << '\n';
  }
}

void writeObj(const Scan& s, std::ostream& o) {
  o << "# scan, mm\n";
  o.precision(9);
  for (size_t i = 0; i < s.points.size(); ++i) {
    o << "v " << s.points[i].x << ' ' << s.points[i].y << ' ' << s.points[i].z;
    if (!s.colours.empty())
      o << ' ' << s.colours[i][0] / 255.0 << ' ' << s.colours[i][1] / 255.0 << ' ' << s.colours[i][2] / 255.0;
    o << '\n';
  }
  for (const auto& t : s.texcoords) o << "vt " << t.x << ' ' << t.y << '\n';
  for (const auto& n : s.normals) o << "vn " << n.x << ' ' << n.y << ' ' << n.z << '\n';
  const bool vt = !s.texcoords.empty(), vn = !s.normals.empty();
  for (const auto& t : s.triangles) {
    o << 'f';
    for (uint32_t c : t) {
      o << ' ' << c + 1;
      if (vt || vn) o << '/' << (vt ? std::to_string(c + 1) : "");
      if (vn) o << '/' << c + 1;
    }
    o << '\n';
  }
}

}  // namespace

void writeScan(const Scan& scan, const std::filesystem::path& path, bool ascii) {
  if (auto p = scan.problem())
    throw core::DataError("cannot write an invalid scan: " + *p, core::ErrorContext::inFile(path));
  std::string ext = core::toLowerAscii(path.extension().string());
  if (ext != ".ply" && ext != ".obj")
    throw core::IoError("scans are written as .ply or .obj", core::ErrorContext::inFile(path));
  auto tmp = path;
  tmp += ".writing";
  {
    std::ofstream o(tmp, std::ios::binary);
    if (!o)
      throw core::IoError("cannot write the scan (folder missing or read-only?)", core::ErrorContext::inFile(path));
    if (ext == ".ply")
      writePly(scan, o, ascii);
    else
      writeObj(scan, o);
    o.flush();
    if (!o) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw core::IoError("cannot write the scan (disk full?)", core::ErrorContext::inFile(path));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw core::IoError("cannot put the scan in place: " + ec.message(), core::ErrorContext::inFile(path));
}

}  // namespace thead::mesh
