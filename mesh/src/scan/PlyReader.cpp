// PLY (Turk's polygon file format): ASCII and binary of both endians; vertex positions, normals,
// colours and texture coordinates; faces as vertex index lists (texture coordinates per corner
// taken to the vertex where the vertex has none); other elements skipped.
#include <map>

#include "ScanParsing.h"

namespace thead::mesh::detail {
namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> plyType(std::string_view t) {
  static const std::map<std::string_view, PlyType> types{
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  auto it = types.find(t);
  if (it == types.end()) return std::nullopt;
  return it->second;
}

size_t sizeOf(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 1;
}

bool isFloat(PlyType t) { return t == PlyType::Float32 || t == PlyType::Float64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool list = false;
  PlyType countType = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  int64_t count = 0;
  int line = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };

struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  std::string textureFile;
  size_t bodyStart = 0;
  int bodyLine = 1;
};

PlyHeader readHeader(TextCursor& c) {
  PlyHeader h;
  std::string_view line;
  if (!c.nextLine(line) || line != "ply")
    c.source().failAtLine("not a PLY file: it must start with the line \"ply\"", 1);
  bool haveFormat = false;
  std::vector<std::string_view> f;
  for (;;) {
    if (!c.nextLine(line)) c.fail("the PLY header has no end_header line (truncated?)");
    splitFields(line, f);
    if (f.empty()) continue;
    const int at = c.line();
    if (f[0] == "end_header") break;
    if (f[0] == "comment" || f[0] == "obj_info") {
      if (f.size() >= 3 && (f[1] == "TextureFile" || f[1] == "texturefile")) h.textureFile = std::string(f[2]);
      continue;
    }
    if (f[0] == "format") {
      if (f.size() < 2) c.source().failAtLine("the PLY format line names no format", at);
      if (f[1] == "ascii")
        h.format = PlyFormat::Ascii;
      else if (f[1] == "binary_little_endian")
        h.format = PlyFormat::BinaryLittle;
      else if (f[1] == "binary_big_endian")
        h.format = PlyFormat::BinaryBig;
      else
        c.source().failAtLine(
            "unknown PLY format \"" + std::string(f[1]) + "\" (ascii, binary_little_endian or binary_big_endian)", at);
      haveFormat = true;
    } else if (f[0] == "element") {
      if (f.size() != 3) c.source().failAtLine("a PLY element line is \"element NAME COUNT\"", at);
      PlyElement e;
      e.name = std::string(f[1]);
      e.count = c.parseInteger(f[2], "the element count");
      e.line = at;
      if (e.count < 0) c.source().failAtLine("a negative element count", at);
      h.elements.push_back(std::move(e));
    } else if (f[0] == "property") {
      if (h.elements.empty()) c.source().failAtLine("a PLY property before any element", at);
      PlyProperty p;
      if (f.size() == 5 && f[1] == "list") {
        auto ct = plyType(f[2]), it = plyType(f[3]);
        if (!ct || !it || isFloat(*ct))
          c.source().failAtLine("a PLY list property with unknown or non-integer count type", at);
        p.list = true, p.countType = *ct, p.type = *it, p.name = std::string(f[4]);
      } else if (f.size() == 3) {
        auto t = plyType(f[1]);
        if (!t) c.source().failAtLine("unknown PLY property type \"" + std::string(f[1]) + "\"", at);
        p.type = *t, p.name = std::string(f[2]);
      } else {
        c.source().failAtLine("a PLY property line is \"property TYPE NAME\" or \"property list COUNT_TYPE TYPE NAME\"",
                              at);
      }
      h.elements.back().properties.push_back(std::move(p));
    } else {
      c.source().failAtLine("unknown PLY header line \"" + std::string(line.substr(0, 40)) + "\"", at);
    }
  }
  if (!haveFormat) c.fail("the PLY header has no format line");
  h.bodyStart = c.position();
  h.bodyLine = c.line() + 1;
  return h;
}

/// Reads values of the body, ASCII or binary, behind one interface.
class PlyValues {
 public:
  PlyValues(const ScanSource& src, const PlyHeader& h)
      : ascii_(h.format == PlyFormat::Ascii),
        text_(src, h.bodyStart, h.bodyLine),
        bin_(src, h.bodyStart, h.format == PlyFormat::BinaryBig) {}

  double value(PlyType t, const char* what) {
    if (ascii_) return text_.number(what);
    switch (t) {
      case PlyType::Int8:
        return bin_.read<int8_t>(what);
      case PlyType::UInt8:
        return bin_.read<uint8_t>(what);
      case PlyType::Int16:
        return bin_.read<int16_t>(what);
      case PlyType::UInt16:
        return bin_.read<uint16_t>(what);
      case PlyType::Int32:
        return bin_.read<int32_t>(what);
      case PlyType::UInt32:
        return bin_.read<uint32_t>(what);
      case PlyType::Float32:
        return bin_.read<float>(what);
      case PlyType::Float64:
        return bin_.read<double>(what);
    }
    return 0;
  }
  int64_t count(PlyType t, const char* what) {
    if (ascii_) return text_.integer(what);
    return static_cast<int64_t>(value(t, what));
  }
  void skip(PlyType t, const char* what) {
    if (ascii_)
      text_.token(what);
    else
      bin_.skip(sizeOf(t), what);
  }
  size_t left() const { return ascii_ ? text_.source().bytes.size() - text_.position() : bin_.left(); }
  [[noreturn]] void fail(const std::string& what) const {
    if (ascii_) text_.fail(what);
    bin_.fail(what);
  }
  void tick() { ascii_ ? text_.tick() : bin_.tick(); }
  bool ascii() const { return ascii_; }

 private:
  bool ascii_;
  TextCursor text_;
  BinaryCursor bin_;
};

size_t minBytes(const PlyElement& e, bool ascii) {
  size_t n = 0;
  for (const auto& p : e.properties) n += ascii ? 2 : sizeOf(p.list ? p.countType : p.type);
  return std::max<size_t>(n, 1);
}

enum Role { kNone = -1, kX, kY, kZ, kNx, kNy, kNz, kR, kG, kB, kU, kV, kRoles };

int roleOf(const std::string& n) {
  static const std::map<std::string, int> roles{{"x", kX},
                                                {"y", kY},
                                                {"z", kZ},
                                                {"nx", kNx},
                                                {"ny", kNy},
                                                {"nz", kNz},
                                                {"normal_x", kNx},
                                                {"normal_y", kNy},
                                                {"normal_z", kNz},
                                                {"red", kR},
                                                {"green", kG},
                                                {"blue", kB},
                                                {"r", kR},
                                                {"g", kG},
                                                {"b", kB},
                                                {"diffuse_red", kR},
                                                {"diffuse_green", kG},
                                                {"diffuse_blue", kB},
                                                {"s", kU},
                                                {"t", kV},
                                                {"u", kU},
                                                {"v", kV},
                                                {"texture_u", kU},
                                                {"texture_v", kV},
                                                {"texture_s", kU},
                                                {"texture_t", kV}};
  auto it = roles.find(n);
  return it == roles.end() ? kNone : it->second;
}

void readVertices(PlyValues& in, const PlyElement& e, Scan& scan) {
  std::vector<int> role(e.properties.size(), kNone);
  bool have[kRoles] = {};
  bool floatColour = false;
  for (size_t i = 0; i < e.properties.size(); ++i) {
    const auto& p = e.properties[i];
    if (p.list) continue;
    role[i] = roleOf(p.name);
    if (role[i] != kNone) {
      if (have[role[i]])
        role[i] = kNone;  // the first of two spellings
      else
        have[role[i]] = true;
    }
    if (role[i] >= kR && role[i] <= kB && isFloat(p.type)) floatColour = true;
  }
  if (!have[kX] || !have[kY] || !have[kZ]) in.fail("the PLY vertex element has no x, y and z properties");
  const bool normals = have[kNx] && have[kNy] && have[kNz];
  const bool colours = have[kR] && have[kG] && have[kB];
  const bool tex = have[kU] && have[kV];
  const size_t n = static_cast<size_t>(e.count);
  scan.points.resize(n);
  if (normals) scan.normals.resize(n);
  if (colours) scan.colours.resize(n);
  if (tex) scan.texcoords.resize(n);
  double v[kRoles] = {};
  for (size_t k = 0; k < n; ++k) {
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const auto& p = e.properties[i];
      if (p.list) {
        int64_t m = in.count(p.countType, "a list count");
        if (m < 0 || static_cast<uint64_t>(m) > in.left()) in.fail("a PLY list count out of range");
        for (int64_t j = 0; j < m; ++j) in.skip(p.type, "a list item");
      } else if (role[i] == kNone) {
        in.skip(p.type, "a vertex property");
      } else {
        v[role[i]] = in.value(p.type, "a vertex property");
      }
    }
    if (!finite3(v[kX], v[kY], v[kZ])) in.fail("vertex " + std::to_string(k) + " is not a finite point");
    scan.points[k] = glm::vec3(v[kX], v[kY], v[kZ]);
    if (normals) scan.normals[k] = glm::vec3(v[kNx], v[kNy], v[kNz]);
    if (colours) {
      const double f = floatColour ? 255.0 : 1.0;
      for (int c = 0; c < 3; ++c) scan.colours[k][c] = toByte(v[kR + c] * f);
    }
    if (tex) scan.texcoords[k] = glm::vec2(v[kU], v[kV]);
    in.tick();
  }
}

void readFaces(PlyValues& in, const PlyElement& e, Scan& scan, std::vector<bool>& texSet) {
  int indexProp = -1, texProp = -1;
  for (size_t i = 0; i < e.properties.size(); ++i) {
    const auto& p = e.properties[i];
    if (p.list && indexProp < 0 && (p.name == "vertex_indices" || p.name == "vertex_index")) indexProp = int(i);
    if (p.list && texProp < 0 && p.name == "texcoord") texProp = int(i);
  }
  if (indexProp < 0) in.fail("the PLY face element has no vertex_indices list");
  const bool texFromFaces = texProp >= 0 && scan.texcoords.empty();
  if (texFromFaces) {
    scan.texcoords.assign(scan.points.size(), glm::vec2(0.0f));
    texSet.assign(scan.points.size(), false);
  }
  std::vector<uint32_t> corners;
  std::vector<double> tex;
  for (int64_t k = 0; k < e.count; ++k) {
    corners.clear(), tex.clear();
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const auto& p = e.properties[i];
      if (!p.list) {
        in.skip(p.type, "a face property");
        continue;
      }
      int64_t m = in.count(p.countType, "a list count");
      if (m < 0 || static_cast<uint64_t>(m) > in.left())
        in.fail("face " + std::to_string(k) + ": a list count out of range");
      for (int64_t j = 0; j < m; ++j) {
        if (int(i) == indexProp) {
          double x = in.value(p.type, "a face's vertex index");
          if (!(x >= 0 && x < double(scan.points.size())) || x != std::floor(x))
            in.fail("face " + std::to_string(k) + " names vertex " + numberText(x) + " of " +
                    std::to_string(scan.points.size()));
          corners.push_back(static_cast<uint32_t>(x));
        } else if (int(i) == texProp && texFromFaces) {
          tex.push_back(in.value(p.type, "a texture coordinate"));
        } else {
          in.skip(p.type, "a list item");
        }
      }
    }
    if (texFromFaces && tex.size() == 2 * corners.size())
      for (size_t j = 0; j < corners.size(); ++j)
        if (!texSet[corners[j]]) {
          scan.texcoords[corners[j]] = glm::vec2(tex[2 * j], tex[2 * j + 1]);
          texSet[corners[j]] = true;
        }
    if (corners.size() >= 3) addPolygon(scan, corners.data(), corners.size());
    in.tick();
  }
}

}  // namespace

std::string readPly(const ScanSource& src, Scan& scan) {
  TextCursor header(src);
  PlyHeader h = readHeader(header);
  PlyValues in(src, h);
  bool sawVertices = false;
  std::vector<bool> texSet;
  for (const auto& e : h.elements) {
    src.checkCount(e.count, minBytes(e, in.ascii()), in.left(), e.name + " entries", e.line);
    if (e.name == "vertex") {
      if (sawVertices) in.fail("a second PLY vertex element");
      readVertices(in, e, scan);
      sawVertices = true;
    } else if (e.name == "face" && sawVertices) {
      readFaces(in, e, scan, texSet);
    } else {
      for (int64_t k = 0; k < e.count; ++k)
        for (const auto& p : e.properties) {
          if (!p.list) {
            in.skip(p.type, "a property");
            continue;
          }
          int64_t m = in.count(p.countType, "a list count");
          if (m < 0 || static_cast<uint64_t>(m) > in.left()) in.fail("a PLY list count out of range");
          for (int64_t j = 0; j < m; ++j) in.skip(p.type, "a list item");
        }
    }
  }
  if (!sawVertices) src.fail("the PLY file has no vertex element");
  if (!h.textureFile.empty()) scan.texture = h.textureFile;
  switch (h.format) {
    case PlyFormat::Ascii:
      return "PLY ASCII";
    case PlyFormat::BinaryLittle:
      return "PLY binary little-endian";
    case PlyFormat::BinaryBig:
      return "PLY binary big-endian";
  }
  return "PLY";
}

}  // namespace thead::mesh::detail
