// VTK legacy files (vtkDataWriter's .vtk): POLYDATA in ASCII or BINARY (big-endian), cells in
// the classic "n i0 i1 ..." form or the OFFSETS/CONNECTIVITY form of version 5; point data
// read: normals, texture coordinates, colour scalars; other arrays and cell data skipped.
#include "ScanParsing.h"

namespace thead::mesh::detail {
namespace {

size_t vtkTypeSize(const std::string& t) {
  if (t == "bit") return 0;  // not supported as data here
  if (t == "unsigned_char" || t == "char" || t == "signed_char") return 1;
  if (t == "unsigned_short" || t == "short") return 2;
  if (t == "unsigned_int" || t == "int" || t == "float" || t == "vtkidtype") return 4;
  if (t == "unsigned_long" || t == "long" || t == "double" || t == "vtktypeint64" || t == "vtktypeuint64") return 8;
  return 0;
}

class VtkBody {
 public:
  VtkBody(const ScanSource& src, bool binary, const TextCursor& start) : src_(src), text_(start), binary_(binary) {}

  TextCursor& text() { return text_; }
  bool binary() const { return binary_; }
  const ScanSource& source() const { return src_; }
  std::string word(const char* what) { return std::string(text_.token(what)); }
  std::string lowerWord(const char* what) { return lower(text_.token(what)); }
  int64_t count(const char* what) {
    int64_t n = text_.integer(what);
    if (n < 0) text_.fail(std::string("a negative ") + what);
    return n;
  }

  /// Reads n values of type (VTK's type names) into out (when out is null, skips them).
  void values(const std::string& type, int64_t n, std::vector<double>* out, const char* what) {
    const size_t size = vtkTypeSize(type);
    if (size == 0) text_.fail("unsupported VTK data type \"" + type + "\"");
    src_.checkCount(n, binary_ ? size : 2, src_.bytes.size() - text_.position(), what, text_.line());
    if (out) out->resize(size_t(n));
    if (!binary_) {
      for (int64_t i = 0; i < n; ++i) {
        std::string_view t = text_.token(what);
        double v = text_.parseNumber(t, what);
        if (out) (*out)[size_t(i)] = v;
        text_.tick();
      }
      return;
    }
    text_.skipLine();  // binary data start on the line after their keyword
    BinaryCursor b(src_, text_.position(), true);
    if (!out) {
      b.skip(size_t(n) * size, what);
    } else {
      for (int64_t i = 0; i < n; ++i) (*out)[size_t(i)] = one(b, type, what);
    }
    text_.seek(b.position());
  }

 private:
  static double one(BinaryCursor& b, const std::string& t, const char* what) {
    if (t == "unsigned_char") return b.read<uint8_t>(what);
    if (t == "char" || t == "signed_char") return b.read<int8_t>(what);
    if (t == "unsigned_short") return b.read<uint16_t>(what);
    if (t == "short") return b.read<int16_t>(what);
    if (t == "unsigned_int") return b.read<uint32_t>(what);
    if (t == "int" || t == "vtkidtype") return b.read<int32_t>(what);
    if (t == "float") return b.read<float>(what);
    if (t == "double") return b.read<double>(what);
    if (t == "unsigned_long" || t == "vtktypeuint64") return double(b.read<uint64_t>(what));
    return double(b.read<int64_t>(what));
  }

  const ScanSource& src_;
  TextCursor text_;
  bool binary_;
};

/// Cells of a POLYGONS / TRIANGLE_STRIPS / VERTICES / LINES section as corner lists.
std::vector<std::vector<uint32_t>> readCells(VtkBody& in, int64_t cells, int64_t size, size_t points) {
  std::vector<std::vector<uint32_t>> out;
  std::string_view peek;
  TextCursor probe = in.text();
  std::vector<double> offsets, conn;
  if (probe.nextToken(peek) && lower(peek) == "offsets") {  // version 5: OFFSETS and CONNECTIVITY arrays
    in.word("OFFSETS");
    std::string type = in.lowerWord("the offsets' type");
    in.values(type, cells, &offsets, "cell offsets");
    if (in.lowerWord("CONNECTIVITY") != "connectivity") in.text().fail("OFFSETS must be followed by CONNECTIVITY");
    type = in.lowerWord("the connectivity's type");
    in.values(type, size, &conn, "cell connectivity");
    for (size_t c = 0; c + 1 < offsets.size(); ++c) {
      double a = offsets[c], b = offsets[c + 1];
      if (!(a >= 0 && a <= b && b <= double(conn.size())))
        in.text().fail("cell " + std::to_string(c) + "'s offsets are out of range");
      out.emplace_back();
      for (size_t k = size_t(a); k < size_t(b); ++k) {
        if (!(conn[k] >= 0 && conn[k] < double(points)))
          in.text().fail("cell " + std::to_string(c) + " names point " + numberText(conn[k]) + " of " +
                         std::to_string(points));
        out.back().push_back(uint32_t(conn[k]));
      }
    }
    return out;
  }
  std::vector<double> flat;
  in.values("int", size, &flat, "cell connectivity");
  size_t k = 0;
  for (int64_t c = 0; c < cells; ++c) {
    if (k >= flat.size()) in.text().fail("the cell list is shorter than its " + std::to_string(cells) + " cells");
    double m = flat[k++];
    if (!(m >= 0 && m <= double(flat.size() - k)))
      in.text().fail("cell " + std::to_string(c) + "'s corner count runs past the list");
    out.emplace_back();
    for (size_t j = 0; j < size_t(m); ++j, ++k) {
      if (!(flat[k] >= 0 && flat[k] < double(points)))
        in.text().fail("cell " + std::to_string(c) + " names point " + numberText(flat[k]) + " of " +
                       std::to_string(points));
      out.back().push_back(uint32_t(flat[k]));
    }
  }
  return out;
}

/// One attribute array of POINT_DATA / CELL_DATA; kept in scan for point data of the kinds a
/// scan has.
void readAttribute(VtkBody& in, const std::string& kind, int64_t n, bool pointData, Scan& scan) {
  std::vector<double> v;
  if (kind == "scalars") {
    in.word("the scalars' name");
    std::string type = in.lowerWord("the scalars' type");
    std::string_view t;
    TextCursor probe = in.text();
    int64_t comps = 1;
    if (probe.nextToken(t) && lower(t) != "lookup_table") comps = in.count("the scalars' components");
    if (comps < 1 || comps > 4) in.text().fail("scalars have 1 to 4 components");
    if (in.lowerWord("LOOKUP_TABLE") != "lookup_table") in.text().fail("SCALARS must be followed by LOOKUP_TABLE");
    in.word("the lookup table's name");
    in.values(type, n * comps, nullptr, "scalars");
  } else if (kind == "color_scalars") {
    in.word("the colours' name");
    int64_t comps = in.count("the colours' components");
    if (comps < 1 || comps > 4) in.text().fail("colour scalars have 1 to 4 components");
    // ASCII colours are floats in [0, 1], binary ones unsigned bytes.
    const bool bytes = in.binary();
    in.values(bytes ? "unsigned_char" : "float", n * comps, &v, "colours");
    const double scale = bytes ? 1.0 : 255.0;
    if (pointData && comps >= 3) {
      scan.colours.resize(size_t(n));
      for (size_t i = 0; i < size_t(n); ++i)
        for (int c = 0; c < 3; ++c) scan.colours[i][size_t(c)] = toByte(v[i * size_t(comps) + c] * scale);
    }
  } else if (kind == "lookup_table") {
    in.word("the table's name");
    int64_t size = in.count("the table's size");
    in.source().checkCount(size, 4, in.source().bytes.size(), "lookup table entries", in.text().line());
    in.values("float", size * 4, nullptr, "a lookup table");
  } else if (kind == "vectors" || kind == "normals") {
    in.word("the array's name");
    std::string type = in.lowerWord("the array's type");
    in.values(type, n * 3, &v, kind == "normals" ? "normals" : "vectors");
    if (pointData && kind == "normals") {
      scan.normals.resize(size_t(n));
      for (size_t i = 0; i < size_t(n); ++i) scan.normals[i] = glm::vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    }
  } else if (kind == "texture_coordinates") {
    in.word("the coordinates' name");
    int64_t dim = in.count("the coordinates' dimension");
    if (dim < 1 || dim > 3) in.text().fail("texture coordinates have 1 to 3 dimensions");
    std::string type = in.lowerWord("the coordinates' type");
    in.values(type, n * dim, &v, "texture coordinates");
    if (pointData && dim >= 2) {
      scan.texcoords.resize(size_t(n));
      for (size_t i = 0; i < size_t(n); ++i) scan.texcoords[i] = glm::vec2(v[i * size_t(dim)], v[i * size_t(dim) + 1]);
    }
  } else if (kind == "tensors") {
    in.word("the tensors' name");
    std::string type = in.lowerWord("the tensors' type");
    in.values(type, n * 9, nullptr, "tensors");
  } else if (kind == "field") {
    in.word("the field's name");
    int64_t arrays = in.count("the field's array count");
    if (arrays > 10000) in.text().fail("a field of more than 10000 arrays");
    for (int64_t a = 0; a < arrays; ++a) {
      in.word("the array's name");
      int64_t comps = in.count("the array's components"), tuples = in.count("the array's tuples");
      if (comps > 4096) in.text().fail("an array of more than 4096 components");
      in.source().checkCount(tuples, 1, in.source().bytes.size(), "array tuples", in.text().line());
      std::string type = in.lowerWord("the array's type");
      in.values(type, comps * tuples, nullptr, "a field array");
    }
  } else {
    in.text().fail("unknown VTK attribute \"" + kind + "\"");
  }
}

}  // namespace

std::string readVtk(const ScanSource& src, Scan& scan) {
  TextCursor head(src);
  std::string_view line;
  if (!head.nextLine(line) || line.substr(0, 22) != "# vtk DataFile Version")
    src.failAtLine("not a VTK legacy file: it must start with \"# vtk DataFile Version\"", 1);
  if (!head.nextLine(line)) src.failAtLine("the VTK file ends after its first line", 1);
  std::string_view enc;
  if (!head.nextToken(enc)) src.failAtLine("the VTK file has no ASCII or BINARY line", 3);
  const std::string encoding = lower(enc);
  if (encoding != "ascii" && encoding != "binary") head.fail("the third line of a VTK file is ASCII or BINARY");
  const bool binary = encoding == "binary";
  VtkBody in(src, binary, head);
  if (in.lowerWord("DATASET") != "dataset") in.text().fail("the VTK file has no DATASET line");
  std::string dataset = in.lowerWord("the dataset type");
  if (dataset != "polydata") in.text().fail("the VTK dataset is " + dataset + "; scans are read from POLYDATA");
  int64_t points = -1;
  std::string section;  // "point_data" / "cell_data" once reached
  int64_t attributeCount = 0;
  std::string_view w;
  while (in.text().nextToken(w)) {
    std::string key = lower(w);
    if (key == "points") {
      if (points >= 0) in.text().fail("a second POINTS section");
      points = in.count("the point count");
      std::string type = in.lowerWord("the points' type");
      std::vector<double> v;
      in.values(type, points * 3, &v, "points");
      scan.points.resize(size_t(points));
      for (size_t i = 0; i < size_t(points); ++i) {
        if (!finite3(v[3 * i], v[3 * i + 1], v[3 * i + 2]))
          in.text().fail("point " + std::to_string(i) + " is not a finite point");
        scan.points[i] = glm::vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
      }
    } else if (key == "polygons" || key == "triangle_strips" || key == "vertices" || key == "lines") {
      if (points < 0) in.text().fail("cells before the POINTS section");
      int64_t cells = in.count("the cell count"), size = in.count("the cell list size");
      auto list = readCells(in, cells, size, size_t(points));
      if (key == "polygons") {
        for (auto& c : list)
          if (c.size() >= 3) addPolygon(scan, c.data(), c.size());
      } else if (key == "triangle_strips") {
        for (auto& c : list)
          for (size_t k = 2; k < c.size(); ++k) {
            uint32_t t[3] = {c[k - 2], c[k - 1], c[k]};
            if (k % 2) std::swap(t[0], t[1]);
            addPolygon(scan, t, 3);
          }
      }
    } else if (key == "point_data" || key == "cell_data") {
      section = key;
      attributeCount = in.count("the attribute count");
      src.checkCount(attributeCount, 1, src.bytes.size(), key == "point_data" ? "point attributes" : "cell attributes",
                     in.text().line());
      if (key == "point_data" && attributeCount != points)
        in.text().fail("POINT_DATA counts " + std::to_string(attributeCount) + " for " + std::to_string(points) +
                       " points");
    } else if (key == "metadata") {
      std::string_view l;
      while (in.text().nextLine(l) && !l.empty()) {
      }
    } else if (!section.empty()) {
      readAttribute(in, key, attributeCount, section == "point_data", scan);
    } else if (key == "field") {
      readAttribute(in, key, 0, false, scan);
    } else {
      in.text().fail("unknown VTK section \"" + std::string(w.substr(0, 40)) + "\"");
    }
  }
  if (points < 0) src.fail("the VTK file has no POINTS section");
  return binary ? "VTK legacy binary polydata" : "VTK legacy ASCII polydata";
}

}  // namespace thead::mesh::detail
