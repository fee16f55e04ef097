// Point lists: PCD (PCL's format: ascii, binary and LZF-compressed binary_compressed) and
// XYZ/ASC/PTS/TXT/CSV columns (x y z, with intensity, colour or normals told by the columns).
#include "ScanParsing.h"

namespace thead::mesh::detail {
namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  size_t offset = 0;  ///< bytes into a point's record (binary)
};

/// LZF decompression (the format PCL's binary_compressed uses); false on a malformed stream.
bool lzfDecompress(const unsigned char* in, size_t inLen, unsigned char* out, size_t outLen) {
  size_t ip = 0, op = 0;
  while (ip < inLen) {
    unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      size_t len = ctrl + 1;
      if (ip + len > inLen || op + len > outLen) return false;
      std::memcpy(out + op, in + ip, len);
      ip += len, op += len;
    } else {
      size_t len = ctrl >> 5;
      size_t back = (ctrl & 0x1f) << 8;
      if (len == 7) {
        if (ip >= inLen) return false;
        len += in[ip++];
      }
      if (ip >= inLen) return false;
      back += in[ip++];
      len += 2;
      if (back + 1 > op || op + len > outLen) return false;
      size_t ref = op - back - 1;
      for (size_t k = 0; k < len; ++k) out[op++] = out[ref + k];
    }
  }
  return op == outLen;
}

double fieldValue(const unsigned char* p, const PcdField& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      }
      if (f.size == 8) {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
      break;
    case 'U':
      if (f.size == 1) return p[0];
      if (f.size == 2) {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return v;
      }
      if (f.size == 4) {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      if (f.size == 8) {
        uint64_t v;
        std::memcpy(&v, p, 8);
        return double(v);
      }
      break;
    case 'I':
      if (f.size == 1) return int8_t(p[0]);
      if (f.size == 2) {
        int16_t v;
        std::memcpy(&v, p, 2);
        return v;
      }
      if (f.size == 4) {
        int32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      if (f.size == 8) {
        int64_t v;
        std::memcpy(&v, p, 8);
        return double(v);
      }
      break;
  }
  return 0;
}

/// PCL packs colour as the bits of a float (or a uint32): 0x00RRGGBB.
std::array<uint8_t, 3> unpackRgb(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return {uint8_t((v >> 16) & 0xff), uint8_t((v >> 8) & 0xff), uint8_t(v & 0xff)};
}

}  // namespace

/// The PCD header: its fields, point count, DATA encoding and the line it ends on.
struct PcdHeader {
  std::vector<PcdField> fields;
  int64_t points = -1;
  std::string data;
  int line = 0;
};

PcdHeader readPcdHeader(TextCursor& c, const ScanSource& src) {
  PcdHeader h;
  std::vector<PcdField>& fields = h.fields;
  int64_t& points = h.points;
  std::string& data = h.data;
  int& headerLine = h.line;
  int64_t width = -1, height = 1;
  std::string_view line;
  std::vector<std::string_view> f;
  while (data.empty()) {
    if (!c.nextLine(line)) c.fail("the PCD header has no DATA line (truncated?)");
    splitFields(line, f);
    if (f.empty() || f[0][0] == '#') continue;
    headerLine = c.line();
    const std::string key = lower(f[0]);
    auto perField = [&](const char* what) {
      if (fields.empty()) c.fail(std::string("the PCD ") + what + " line comes before FIELDS");
      if (f.size() != fields.size() + 1)
        c.fail(std::string("the PCD ") + what + " line has " + std::to_string(f.size() - 1) + " entries for " +
               std::to_string(fields.size()) + " fields");
    };
    if (key == "version" || key == "viewpoint") continue;
    if (key == "fields" || key == "columns") {
      fields.clear();
      for (size_t i = 1; i < f.size(); ++i) fields.push_back({std::string(f[i])});
    } else if (key == "size") {
      perField("SIZE");
      for (size_t i = 0; i < fields.size(); ++i) {
        fields[i].size = int(c.parseInteger(f[i + 1], "a field size"));
        if (fields[i].size != 1 && fields[i].size != 2 && fields[i].size != 4 && fields[i].size != 8)
          c.fail("a PCD field size must be 1, 2, 4 or 8 bytes");
      }
    } else if (key == "type") {
      perField("TYPE");
      for (size_t i = 0; i < fields.size(); ++i) {
        if (f[i + 1].size() != 1 || std::string_view("FUI").find(f[i + 1][0]) == std::string_view::npos)
          c.fail("a PCD field type must be F, U or I");
        fields[i].type = f[i + 1][0];
      }
    } else if (key == "count") {
      perField("COUNT");
      for (size_t i = 0; i < fields.size(); ++i) {
        int64_t n = c.parseInteger(f[i + 1], "a field count");
        if (n < 1 || n > 4096) c.fail("a PCD field count must be 1 to 4096");
        fields[i].count = int(n);
      }
    } else if (key == "width") {
      width = c.parseInteger(f.size() > 1 ? f[1] : "", "the width");
    } else if (key == "height") {
      height = c.parseInteger(f.size() > 1 ? f[1] : "", "the height");
    } else if (key == "points") {
      points = c.parseInteger(f.size() > 1 ? f[1] : "", "the point count");
    } else if (key == "data") {
      if (f.size() < 2) c.fail("the PCD DATA line names no encoding");
      data = lower(f[1]);
      if (data != "ascii" && data != "binary" && data != "binary_compressed")
        c.fail("unknown PCD DATA \"" + data + "\" (ascii, binary or binary_compressed)");
    } else {
      c.fail("unknown PCD header line \"" + std::string(line.substr(0, 40)) + "\"");
    }
  }
  if (points < 0) {
    if (width < 0 || height < 0) c.fail("the PCD header gives neither POINTS nor WIDTH and HEIGHT");
    src.checkCount(width, 1, src.bytes.size(), "columns", headerLine);
    src.checkCount(height, 1, src.bytes.size(), "rows", headerLine);
    points = width * height;
  }
  return h;
}

std::string readPcd(const ScanSource& src, Scan& scan, size_t& dropped) {
  TextCursor c(src);
  PcdHeader h = readPcdHeader(c, src);
  std::vector<PcdField>& fields = h.fields;
  const int64_t points = h.points;
  const std::string& data = h.data;
  const int headerLine = h.line;
  int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, irgb = -1;
  size_t record = 0;
  for (size_t i = 0; i < fields.size(); ++i) {
    auto& fl = fields[i];
    fl.offset = record;
    record += size_t(fl.size) * size_t(fl.count);
    const std::string n = lower(fl.name);
    int* slot = n == "x"                      ? &ix
                : n == "y"                    ? &iy
                : n == "z"                    ? &iz
                : n == "normal_x"             ? &inx
                : n == "normal_y"             ? &iny
                : n == "normal_z"             ? &inz
                : (n == "rgb" || n == "rgba") ? &irgb
                                              : nullptr;
    if (slot && *slot < 0 && fl.count == 1) *slot = int(i);
  }
  if (ix < 0 || iy < 0 || iz < 0) c.source().failAtLine("the PCD file has no x, y and z fields", headerLine);
  if (irgb >= 0 && fields[irgb].size != 4) irgb = -1;
  const bool normals = inx >= 0 && iny >= 0 && inz >= 0;
  const size_t bodyStart = c.position();
  src.checkCount(points,
                 data == "ascii"    ? 2 * fields.size()
                 : data == "binary" ? record
                                    : 0,
                 src.bytes.size() - bodyStart, "points", headerLine);
  const size_t n = size_t(points);
  scan.points.reserve(n);
  auto keep = [&](double x, double y, double z, const double* nrm, const std::array<uint8_t, 3>* rgb) {
    if (!finite3(x, y, z)) {
      ++dropped;  // organized clouds mark missing points with NaN
      return;
    }
    scan.points.emplace_back(x, y, z);
    if (normals) scan.normals.emplace_back(nrm[0], nrm[1], nrm[2]);
    if (irgb >= 0) scan.colours.push_back(*rgb);
  };
  if (data == "ascii") {
    std::vector<double> v(fields.size());
    std::array<uint8_t, 3> rgb{};
    for (size_t k = 0; k < n; ++k) {
      for (size_t i = 0; i < fields.size(); ++i) {
        for (int j = 0; j < fields[i].count; ++j) {
          std::string_view t = c.token("a point's field");
          if (int(i) == irgb && j == 0) {
            unsigned char bits[4];
            if (fields[i].type == 'F') {
              float fv = float(c.parseNumber(t, "a colour"));
              std::memcpy(bits, &fv, 4);
            } else {
              uint32_t u = uint32_t(c.parseInteger(t, "a colour"));
              std::memcpy(bits, &u, 4);
            }
            rgb = unpackRgb(bits);
          } else if (j == 0 && (int(i) == ix || int(i) == iy || int(i) == iz ||
                                (normals && (int(i) == inx || int(i) == iny || int(i) == inz)))) {
            if (t == "nan" || t == "NaN" || t == "-nan" || t == "inf" || t == "-inf")
              v[i] = std::numeric_limits<double>::quiet_NaN();
            else
              v[i] = c.parseNumber(t, "a coordinate");
          }
        }
      }
      double nrm[3] = {normals ? v[inx] : 0, normals ? v[iny] : 0, normals ? v[inz] : 0};
      keep(v[ix], v[iy], v[iz], nrm, &rgb);
      c.tick();
    }
    return "PCD ascii";
  }
  std::string unpacked;
  const unsigned char* body = reinterpret_cast<const unsigned char*>(src.bytes.data() + bodyStart);
  bool columns = false;  // binary_compressed stores each field's values together
  if (data == "binary_compressed") {
    BinaryCursor b(src, bodyStart, false);
    uint32_t packed = b.read<uint32_t>("the compressed size"), size = b.read<uint32_t>("the uncompressed size");
    if (packed > b.left()) b.fail("the compressed PCD data is shorter than its header says (truncated?)");
    if (uint64_t(size) > uint64_t(packed) * 160 + 64)  // LZF packs at most about 1:100
      b.fail("the compressed PCD data claims " + std::to_string(size) + " bytes from " + std::to_string(packed) +
             ", more than LZF can pack");
    if (uint64_t(size) != uint64_t(record) * n)
      b.fail("the compressed PCD data holds " + std::to_string(size) + " bytes, not the " + std::to_string(record * n) +
             " its fields and points need");
    unpacked.resize(size);
    if (size > 0 && !lzfDecompress(body + 8, packed, reinterpret_cast<unsigned char*>(unpacked.data()), size))
      b.fail("the compressed PCD data is damaged (LZF)");
    body = reinterpret_cast<const unsigned char*>(unpacked.data());
    columns = true;
  }
  auto at = [&](size_t k, int i) {
    const auto& fl = fields[size_t(i)];
    return columns ? body + fl.offset * n + k * size_t(fl.size) * size_t(fl.count) : body + k * record + fl.offset;
  };
  for (size_t k = 0; k < n; ++k) {
    double nrm[3] = {0, 0, 0};
    if (normals)
      nrm[0] = fieldValue(at(k, inx), fields[inx]), nrm[1] = fieldValue(at(k, iny), fields[iny]),
      nrm[2] = fieldValue(at(k, inz), fields[inz]);
    std::array<uint8_t, 3> rgb{};
    if (irgb >= 0) rgb = unpackRgb(at(k, irgb));
    keep(fieldValue(at(k, ix), fields[ix]), fieldValue(at(k, iy), fields[iy]), fieldValue(at(k, iz), fields[iz]), nrm,
         &rgb);
    if ((k & 0xFFFF) == 0 && src.progress) src.progress->report(double(k) / double(n), "reading the scan");
  }
  return columns ? "PCD binary_compressed" : "PCD binary";
}

namespace {

/// How three extra columns of a point list read: a unit vector on every line is a normal,
/// integers 0-255 a colour, numbers in [0, 1] a colour scaled to 1.
enum class Triple { Normal, Colour255, Colour1, Other };

Triple classify(const std::vector<double>& v, size_t stride, size_t at) {
  bool unit = true, byte = true, one = true;
  for (size_t i = at; i + 2 < v.size(); i += stride) {
    double a = v[i], b = v[i + 1], c = v[i + 2];
    double n = std::sqrt(a * a + b * b + c * c);
    if (std::abs(n - 1.0) > 0.05) unit = false;
    for (double x : {a, b, c}) {
      if (!(x >= 0 && x <= 255 && x == std::floor(x))) byte = false;
      if (!(x >= 0 && x <= 1)) one = false;
    }
  }
  return unit ? Triple::Normal : byte ? Triple::Colour255 : one ? Triple::Colour1 : Triple::Other;
}

}  // namespace

std::string readXyz(const ScanSource& src, Scan& scan) {
  TextCursor c(src);
  std::string_view line;
  std::vector<std::string_view> f;
  std::vector<double> values;  // every line's numbers, columns wide
  size_t columns = 0;
  bool firstLine = true;
  auto numeric = [&](std::string_view t) {
    double v;
    const char* b = t.data();
    if (!t.empty() && *b == '+') ++b;
    auto [p, ec] = std::from_chars(b, t.data() + t.size(), v);
    return ec == std::errc() && p == t.data() + t.size();
  };
  while (c.nextLine(line)) {
    splitFields(line, f, true);
    if (f.empty() || f[0][0] == '#' || f[0].substr(0, 2) == "//") continue;
    if (firstLine) {
      firstLine = false;
      if (!numeric(f[0])) continue;  // a header line of column names
      if (f.size() == 1) continue;   // PTS: the point count first
    }
    if (columns == 0) {
      columns = std::min<size_t>(f.size(), 9);
      if (columns < 3) c.fail("a point list needs x, y and z on each line");
    }
    if (f.size() < columns)
      c.fail("this line has " + std::to_string(f.size()) + " numbers, the first had " + std::to_string(columns));
    if (values.size() / columns >= src.options->maxPoints) c.fail("more points than a scan may have");
    for (size_t i = 0; i < columns; ++i)
      values.push_back(c.parseNumber(f[i], i == 0 ? "x" : i == 1 ? "y" : i == 2 ? "z" : "a column"));
    c.tick();
  }
  const size_t n = columns ? values.size() / columns : 0;
  scan.points.resize(n);
  for (size_t k = 0; k < n; ++k)
    scan.points[k] = glm::vec3(values[k * columns], values[k * columns + 1], values[k * columns + 2]);
  auto take = [&](size_t at) {
    Triple t = classify(values, columns, at);
    if (t == Triple::Normal) {
      scan.normals.resize(n);
      for (size_t k = 0; k < n; ++k) {
        const double* v = &values[k * columns + at];
        scan.normals[k] = glm::vec3(v[0], v[1], v[2]);
      }
    } else if (t == Triple::Colour255 || t == Triple::Colour1) {
      const double scale = t == Triple::Colour1 ? 255.0 : 1.0;
      scan.colours.resize(n);
      for (size_t k = 0; k < n; ++k)
        for (int j = 0; j < 3; ++j)
          scan.colours[k][size_t(j)] = uint8_t(std::lround(values[k * columns + at + j] * scale));
    }
  };
  // Columns after x y z: 3 (colour or normal), 4 (intensity, then colour: PTS), 6 (both).
  if (columns == 6) take(3);
  if (columns == 7) take(4);
  if (columns >= 9) take(3), take(6);
  return "point list (" + std::to_string(columns) + " columns)";
}

}  // namespace thead::mesh::detail
