// OBJ (with its MTL's diffuse texture), OFF (COFF, NOFF, STOFF...) and STL (ASCII and binary,
// its triangle soup welded at equal positions).
#include <fstream>
#include <unordered_map>

#include "ScanParsing.h"

namespace thead::mesh::detail {
namespace {

/// The diffuse texture (map_Kd) named by an OBJ's material library, if the library is there.
std::filesystem::path objTexture(const std::filesystem::path& objPath, const std::string& mtllib) {
  if (objPath.empty() || mtllib.empty()) return {};
  auto mtl = objPath.parent_path() / mtllib;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(mtl, ec)) return {};
  std::ifstream in(mtl);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string_view> f;
    splitFields(line, f);
    if (f.size() >= 2 && f[0] == "map_Kd") return objPath.parent_path() / std::string(f.back());
  }
  return {};
}

/// An OBJ index (1-based, or negative: relative to the end) as a 0-based index below count.
bool objIndex(const TextCursor& c, std::string_view t, size_t count, uint32_t& out, const char* what) {
  if (t.empty()) return false;
  int64_t i = c.parseInteger(t, what);
  int64_t k = i > 0 ? i - 1 : int64_t(count) + i;
  if (i == 0 || k < 0 || k >= int64_t(count))
    c.fail(std::string("a face names ") + what + " " + std::to_string(i) + " of " + std::to_string(count));
  out = static_cast<uint32_t>(k);
  return true;
}

}  // namespace

std::string readObj(const ScanSource& src, Scan& scan) {
  TextCursor c(src);
  std::string_view line;
  std::vector<std::string_view> f;
  std::vector<glm::vec2> vt;
  std::vector<glm::vec3> vn;
  std::vector<int64_t> pointTex, pointNormal;  // per point: the vt / vn of its first corner
  std::vector<uint32_t> corners;
  std::string mtllib;
  bool anyColour = false;
  while (c.nextLine(line)) {
    const int at = c.line();
    splitFields(line, f);
    if (f.empty() || f[0][0] == '#') continue;
    auto num = [&](size_t i, const char* what) {
      if (i >= f.size()) src.failAtLine(std::string("the line lacks ") + what, at);
      return c.parseNumber(f[i], what);
    };
    if (f[0] == "v") {
      glm::vec3 p(num(1, "x"), num(2, "y"), num(3, "z"));
      if (scan.points.size() >= src.options->maxPoints) src.failAtLine("more points than a scan may have", at);
      scan.points.push_back(p);
      if (f.size() >= 7) {
        if (!anyColour) scan.colours.assign(scan.points.size() - 1, {0, 0, 0});
        anyColour = true;
        std::array<uint8_t, 3> rgb{};
        for (int k = 0; k < 3; ++k) {
          double v = num(4 + k, "a colour");
          rgb[k] = toByte(v <= 1.0 ? v * 255.0 : v);
        }
        scan.colours.push_back(rgb);
      } else if (anyColour) {
        scan.colours.push_back({0, 0, 0});
      }
      pointTex.push_back(-1), pointNormal.push_back(-1);
    } else if (f[0] == "vt") {
      vt.emplace_back(num(1, "u"), f.size() > 2 ? num(2, "v") : 0.0);
    } else if (f[0] == "vn") {
      vn.emplace_back(num(1, "nx"), num(2, "ny"), num(3, "nz"));
    } else if (f[0] == "f") {
      if (f.size() < 4) src.failAtLine("a face with fewer than three corners", at);
      corners.clear();
      for (size_t k = 1; k < f.size(); ++k) {
        std::string_view corner = f[k];
        size_t s1 = corner.find('/');
        uint32_t v = 0, t = 0, n = 0;
        if (!objIndex(c, corner.substr(0, s1), scan.points.size(), v, "vertex"))
          src.failAtLine("a face corner \"" + std::string(corner.substr(0, 40)) + "\" names no vertex", at);
        if (s1 != std::string_view::npos) {
          std::string_view rest = corner.substr(s1 + 1);
          size_t s2 = rest.find('/');
          if (objIndex(c, rest.substr(0, s2), vt.size(), t, "texture coordinate") && pointTex[v] < 0) pointTex[v] = t;
          if (s2 != std::string_view::npos && objIndex(c, rest.substr(s2 + 1), vn.size(), n, "normal") &&
              pointNormal[v] < 0)
            pointNormal[v] = n;
        }
        corners.push_back(v);
      }
      addPolygon(scan, corners.data(), corners.size());
      c.tick();
    } else if (f[0] == "mtllib" && f.size() >= 2) {
      mtllib = std::string(f[1]);
    }
  }
  const size_t n = scan.points.size();
  if (std::any_of(pointTex.begin(), pointTex.end(), [](int64_t t) { return t >= 0; })) {
    scan.texcoords.assign(n, glm::vec2(0.0f));
    for (size_t i = 0; i < n; ++i)
      if (pointTex[i] >= 0) scan.texcoords[i] = vt[pointTex[i]];
  } else if (vt.size() == n && n > 0) {
    scan.texcoords = vt;  // texture coordinates listed one per vertex, faces without them
  }
  if (std::any_of(pointNormal.begin(), pointNormal.end(), [](int64_t t) { return t >= 0; })) {
    scan.normals.assign(n, glm::vec3(0.0f));
    for (size_t i = 0; i < n; ++i)
      if (pointNormal[i] >= 0) scan.normals[i] = vn[pointNormal[i]];
  } else if (vn.size() == n && n > 0) {
    scan.normals = vn;
  }
  scan.texture = objTexture(src.name, mtllib);
  return "OBJ";
}

std::string readOff(const ScanSource& src, Scan& scan) {
  TextCursor c(src);
  std::string_view line;
  std::vector<std::string_view> f;
  auto nextFields = [&](const char* what) {
    for (;;) {
      if (!c.nextLine(line)) c.fail(std::string("the file ends where ") + what + " was expected (truncated?)");
      size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      splitFields(line, f);
      if (!f.empty()) return;
    }
  };
  nextFields("the OFF header");
  std::string kind(f[0]);
  if (kind.size() < 3 || kind.substr(kind.size() - 3) != "OFF")
    c.fail("not an OFF file: it must start with OFF (or COFF, NOFF, STOFF...)");
  const bool hasN = kind.find('N') != std::string::npos && kind.find('N') < kind.size() - 3;
  const bool hasC = kind.find('C') != std::string::npos;
  const bool hasST = kind.find("ST") != std::string::npos;
  if (kind.find('4') != std::string::npos || kind.find("nOFF") != std::string::npos)
    c.fail("4D and n-dimensional OFF files are not scans");
  std::vector<std::string_view> counts(f.begin() + 1, f.end());
  if (counts.empty()) {
    nextFields("the OFF counts");
    counts = f;
  }
  if (counts.size() < 2) c.fail("the OFF counts line is \"VERTICES FACES EDGES\"");
  int64_t nv = c.parseInteger(counts[0], "the vertex count"), nf = c.parseInteger(counts[1], "the face count");
  src.checkCount(nv, 6, src.bytes.size() - c.position(), "vertices", c.line());
  src.checkCount(nf, 6, src.bytes.size() - c.position(), "faces", c.line());
  scan.points.reserve(size_t(nv));
  if (hasN) scan.normals.reserve(size_t(nv));
  if (hasC) scan.colours.reserve(size_t(nv));
  if (hasST) scan.texcoords.reserve(size_t(nv));
  for (int64_t k = 0; k < nv; ++k) {
    nextFields("a vertex");
    size_t need = 3 + (hasN ? 3 : 0) + (hasC ? 3 : 0) + (hasST ? 2 : 0);
    if (f.size() < need)
      c.fail("vertex " + std::to_string(k) + " has " + std::to_string(f.size()) + " numbers, " + std::to_string(need) +
             " expected");
    size_t i = 0;
    auto num = [&](const char* what) { return c.parseNumber(f[i++], what); };
    double x = num("x"), y = num("y"), z = num("z");
    scan.points.emplace_back(x, y, z);
    if (hasN) {
      double a = num("nx"), b = num("ny"), d = num("nz");
      scan.normals.emplace_back(a, b, d);
    }
    if (hasC) {
      bool ints = f[i].find('.') == std::string_view::npos && f[i + 1].find('.') == std::string_view::npos;
      std::array<uint8_t, 3> rgb{};
      for (int j = 0; j < 3; ++j) rgb[j] = toByte(num("a colour") * (ints ? 1.0 : 255.0));
      scan.colours.push_back(rgb);
      if (hasST && f.size() >= need + 1) ++i;  // an alpha value
    }
    if (hasST) {
      if (i + 2 > f.size()) c.fail("vertex " + std::to_string(k) + " lacks its texture coordinates");
      double s = num("s"), t = num("t");
      scan.texcoords.emplace_back(s, t);
    }
    c.tick();
  }
  std::vector<uint32_t> corners;
  for (int64_t k = 0; k < nf; ++k) {
    nextFields("a face");
    int64_t m = c.parseInteger(f[0], "the face's corner count");
    if (m < 1 || size_t(m) + 1 > f.size()) c.fail("face " + std::to_string(k) + " lists fewer corners than it counts");
    corners.clear();
    for (int64_t j = 1; j <= m; ++j) {
      int64_t v = c.parseInteger(f[size_t(j)], "a corner");
      if (v < 0 || v >= nv)
        c.fail("face " + std::to_string(k) + " names vertex " + std::to_string(v) + " of " + std::to_string(nv));
      corners.push_back(uint32_t(v));
    }
    if (m >= 3) addPolygon(scan, corners.data(), corners.size());
    c.tick();
  }
  return "OFF";
}

namespace {

struct Vec3Hash {
  size_t operator()(const std::array<float, 3>& p) const {
    uint32_t b[3];
    std::memcpy(b, p.data(), sizeof b);
    return (size_t(b[0]) * 73856093u) ^ (size_t(b[1]) * 19349663u) ^ (size_t(b[2]) * 83492791u);
  }
};

/// Welds a triangle soup: equal positions become one point.
class Welder {
 public:
  explicit Welder(Scan& s) : scan_(s) {}
  uint32_t add(float x, float y, float z) {
    std::array<float, 3> key{x == 0.0f ? 0.0f : x, y == 0.0f ? 0.0f : y, z == 0.0f ? 0.0f : z};  // -0 == 0
    auto [it, fresh] = index_.emplace(key, uint32_t(scan_.points.size()));
    if (fresh) scan_.points.emplace_back(x, y, z);
    return it->second;
  }

 private:
  Scan& scan_;
  std::unordered_map<std::array<float, 3>, uint32_t, Vec3Hash> index_;
};

}  // namespace

std::string readStl(const ScanSource& src, Scan& scan) {
  const auto& b = src.bytes;
  bool binary = true;
  if (b.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, b.data() + 80, 4);
    if (b.size() == 84 + 50 * uint64_t(n))
      binary = true;
    else
      binary = b.substr(0, 5) != "solid";
  } else {
    binary = b.substr(0, 5) != "solid";
  }
  Welder weld(scan);
  if (binary) {
    BinaryCursor c(src, 0, false);
    c.skip(80, "the STL header");
    uint32_t n = c.read<uint32_t>("the triangle count");
    if (uint64_t(n) * 50 > c.left())
      c.fail("the STL file declares " + std::to_string(n) + " triangles but is too short to hold them (truncated?)");
    if (uint64_t(n) * 3 > src.options->maxPoints) c.fail("more triangles than a scan may have");
    scan.triangles.reserve(n);
    for (uint32_t t = 0; t < n; ++t) {
      c.skip(12, "a facet normal");
      uint32_t corner[3];
      for (auto& k : corner) {
        float x = c.read<float>("a vertex"), y = c.read<float>("a vertex"), z = c.read<float>("a vertex");
        if (!finite3(x, y, z)) c.fail("triangle " + std::to_string(t) + " has a corner that is not a finite point");
        k = weld.add(x, y, z);
      }
      c.skip(2, "a facet's attribute");
      addPolygon(scan, corner, 3);
      c.tick();
    }
    return "STL binary";
  }
  TextCursor c(src);
  std::string_view t = c.token("solid");
  if (t != "solid") c.fail("not an STL file: ASCII STL starts with \"solid\"");
  std::string_view line;
  c.nextLine(line);  // the solid's name
  std::vector<uint32_t> corners;
  for (;;) {
    std::string_view w;
    if (!c.nextToken(w)) c.fail("the STL file ends before endsolid (truncated?)");
    if (w == "endsolid") break;
    if (w == "vertex") {
      double x = c.number("x"), y = c.number("y"), z = c.number("z");
      if (scan.points.size() >= src.options->maxPoints) c.fail("more points than a scan may have");
      corners.push_back(weld.add(float(x), float(y), float(z)));
    } else if (w == "endloop") {
      if (corners.size() < 3) c.fail("a facet with fewer than three vertices");
      addPolygon(scan, corners.data(), corners.size());
      corners.clear();
      c.tick();
    } else if (w == "facet" || w == "normal" || w == "outer" || w == "loop" || w == "endfacet") {
      if (w == "normal") c.number("nx"), c.number("ny"), c.number("nz");
    } else {
      c.fail("unexpected word \"" + std::string(w.substr(0, 40)) + "\" in an ASCII STL file");
    }
  }
  return "STL ASCII";
}

}  // namespace thead::mesh::detail
