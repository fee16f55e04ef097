// The scan readers: every format with what it carries, units, the Cyberware scan, bad files.
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/mesh/ScanIo.h"

using namespace thead::mesh;
using thead::test::TempDir;

namespace {
constexpr float kCoordTolerance = 1e-4f;  // mm, after a text round trip

/// A square of two triangles, 100 mm a side (a head-sized scan needs no unit conversion), with
/// normals, colours and texture coordinates.
Scan square() {
  Scan s;
  s.points = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  s.normals.assign(4, glm::vec3(0, 0, 1));
  s.colours = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
  s.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  s.triangles = {{0, 1, 2}, {0, 2, 3}};
  return s;
}

void write(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream o(p, std::ios::binary);
  o << bytes;
}

ScanReadResult readText(TempDir& dir, const std::string& name, const std::string& text, ScanReadOptions o = {}) {
  write(dir / name, text);
  return readScan(dir / name, o);
}

/// The message of the DataError reading name throws (empty if none).
std::string errorOf(TempDir& dir, const std::string& name, const std::string& bytes) {
  write(dir / name, bytes);
  try {
    readScan(dir / name);
  } catch (const thead::core::DataError& e) {
    return e.what();
  }
  return "";
}

template <typename T>
void putBig(std::string& s, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (size_t i = sizeof(T); i-- > 0;) s.push_back(char(b[i]));
}
template <typename T>
void putLittle(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

void expectSquareGeometry(const Scan& s) {
  ASSERT_EQ(s.points.size(), 4u);
  ASSERT_EQ(s.triangles.size(), 2u);
  EXPECT_NEAR(s.points[2].x, 100.0f, kCoordTolerance);
  EXPECT_NEAR(s.points[2].y, 100.0f, kCoordTolerance);
  EXPECT_FALSE(s.problem());
}
}  // namespace

class ScanRoundTrip : public ::testing::TestWithParam<std::tuple<const char*, bool>> {};

TEST_P(ScanRoundTrip, KeepsEverythingTheScanHas) {
  TempDir dir;
  auto [ext, ascii] = GetParam();
  auto path = dir / (std::string("square.") + ext);
  writeScan(square(), path, ascii);
  auto r = readScan(path);
  expectSquareGeometry(r.scan);
  EXPECT_EQ(r.units, LengthUnit::Millimetre);
  ASSERT_EQ(r.scan.texcoords.size(), 4u);
  EXPECT_NEAR(r.scan.texcoords[2].x, 1.0f, kCoordTolerance);
  ASSERT_EQ(r.scan.normals.size(), 4u);
  EXPECT_NEAR(r.scan.normals[1].z, 1.0f, kCoordTolerance);
  ASSERT_EQ(r.scan.colours.size(), 4u);
  EXPECT_EQ(r.scan.colours[3][1], 20);
}

INSTANTIATE_TEST_SUITE_P(Formats, ScanRoundTrip,
                         ::testing::Values(std::make_tuple("ply", false), std::make_tuple("ply", true),
                                           std::make_tuple("obj", false)));

TEST(ScanIo, PlyBigEndianWithQuadsAndFloatColours) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment made by hand\nelement vertex 4\nproperty double x\n"
      "property double y\nproperty double z\nproperty float red\nproperty float green\nproperty float blue\n"
      "element face 1\nproperty list uchar uint vertex_indices\nproperty uchar flags\nend_header\n";
  const double p[4][3] = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  for (auto& v : p) {
    for (double c : v) putBig(s, c);
    for (float c : {1.0f, 0.5f, 0.0f}) putBig(s, c);
  }
  s.push_back(4);
  for (uint32_t i : {0u, 1u, 2u, 3u}) putBig(s, i);
  s.push_back(7);
  TempDir dir;
  write(dir / "q.ply", s);
  auto r = readScan(dir / "q.ply");
  EXPECT_EQ(r.format, "PLY binary big-endian");
  expectSquareGeometry(r.scan);
  EXPECT_EQ(r.scan.colours[0][0], 255);
  EXPECT_EQ(r.scan.colours[0][1], 128);
}

TEST(ScanIo, ObjWithSlashedCornersNegativeIndicesAndItsTexture) {
  TempDir dir;
  write(dir / "skin.png", "not really a png");
  write(dir / "head.mtl", "newmtl skin\nmap_Kd skin.png\n");
  auto r = readText(dir, "head.obj",
                    "mtllib head.mtl\nv 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                    "vn 0 0 1\nusemtl skin\nf 1/1/1 2/2/1 3/3/1 -1/-1/1\n");
  expectSquareGeometry(r.scan);
  ASSERT_EQ(r.scan.texcoords.size(), 4u);
  EXPECT_NEAR(r.scan.texcoords[3].y, 1.0f, kCoordTolerance);
  EXPECT_EQ(r.scan.texture.filename(), "skin.png");
  EXPECT_EQ(r.scan.normals.size(), 4u);
}

TEST(ScanIo, OffWithColours) {
  TempDir dir;
  auto r = readText(dir, "q.off",
                    "COFF\n# a comment\n4 1 0\n0 0 0 255 0 0 255\n100 0 0 0 255 0 255\n100 100 0 0 0 255 255\n"
                    "0 100 0 1 2 3 255\n4 0 1 2 3\n");
  expectSquareGeometry(r.scan);
  EXPECT_EQ(r.scan.colours[1][1], 255);
}

TEST(ScanIo, StlBinaryAndAsciiAreWeldedIntoAMesh) {
  TempDir dir;
  std::string b(80, ' ');
  putLittle(b, uint32_t(2));
  const float tris[2][3][3] = {{{0, 0, 0}, {100, 0, 0}, {100, 100, 0}}, {{0, 0, 0}, {100, 100, 0}, {0, 100, 0}}};
  for (auto& t : tris) {
    for (float n : {0.0f, 0.0f, 1.0f}) putLittle(b, n);
    for (auto& v : t)
      for (float c : v) putLittle(b, c);
    putLittle(b, uint16_t(0));
  }
  write(dir / "b.stl", b);
  auto rb = readScan(dir / "b.stl");
  EXPECT_EQ(rb.format, "STL binary");
  expectSquareGeometry(rb.scan);
  auto ra =
      readText(dir, "a.stl",
               "solid sq\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 100 0 0\nvertex 100 100 0\nendloop\n"
               "endfacet\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 100 100 0\nvertex 0 100 0\nendloop\n"
               "endfacet\nendsolid sq\n");
  EXPECT_EQ(ra.format, "STL ASCII");
  expectSquareGeometry(ra.scan);
}

TEST(ScanIo, PcdAsciiBinaryAndCompressedWithNaNPointsDropped) {
  TempDir dir;
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ";
  auto a = readText(dir, "a.pcd", header + "ascii\n0 0 0 16711680\n100 50 0 65280\nnan nan nan 0\n");
  EXPECT_EQ(a.scan.points.size(), 2u);
  EXPECT_EQ(a.droppedPoints, 1u);
  EXPECT_EQ(a.scan.colours[0][0], 255);
  EXPECT_EQ(a.scan.colours[1][1], 255);
  const float pts[3][3] = {{0, 0, 0}, {100, 50, 0}, {0, 100, 30}};
  const uint32_t rgb[3] = {0xff0000, 0x00ff00, 0x0000ff};
  std::string bin = header + "binary\n";
  for (int i = 0; i < 3; ++i) {
    for (float c : pts[i]) putLittle(bin, c);
    putLittle(bin, rgb[i]);
  }
  write(dir / "b.pcd", bin);
  auto b = readScan(dir / "b.pcd");
  EXPECT_EQ(b.format, "PCD binary");
  ASSERT_EQ(b.scan.points.size(), 3u);
  EXPECT_NEAR(b.scan.points[2].z, 30.0f, kCoordTolerance);
  // binary_compressed: fields stored one after another, LZF-packed (literal runs only here).
  std::string raw;
  for (int f = 0; f < 4; ++f)
    for (int i = 0; i < 3; ++i) {
      if (f < 3)
        putLittle(raw, pts[i][f]);
      else
        putLittle(raw, rgb[i]);
    }
  std::string packed;
  for (size_t k = 0; k < raw.size(); k += 32) {
    size_t n = std::min<size_t>(32, raw.size() - k);
    packed.push_back(char(n - 1));
    packed += raw.substr(k, n);
  }
  std::string comp = header + "binary_compressed\n";
  putLittle(comp, uint32_t(packed.size()));
  putLittle(comp, uint32_t(raw.size()));
  comp += packed;
  write(dir / "c.pcd", comp);
  auto c = readScan(dir / "c.pcd");
  EXPECT_EQ(c.format, "PCD binary_compressed");
  ASSERT_EQ(c.scan.points.size(), 3u);
  EXPECT_NEAR(c.scan.points[1].y, 50.0f, kCoordTolerance);
  EXPECT_EQ(c.scan.colours[2][2], 255);
}

TEST(ScanIo, PointListsTellColoursFromNormalsAndSkipTheirHeader) {
  TempDir dir;
  auto rgb = readText(dir, "a.xyz", "X Y Z R G B\n0 0 0 255 0 0\n100,0,0,0,255,0\n0;100;0;0;0;255\n");
  ASSERT_EQ(rgb.scan.points.size(), 3u);
  EXPECT_EQ(rgb.scan.colours.size(), 3u);
  EXPECT_TRUE(rgb.scan.normals.empty());
  auto nrm = readText(dir, "b.asc", "# normals\n0 0 0 0 0 1\n100 0 0 0 0.6 0.8\n0 100 0 0 0 1\n");
  EXPECT_EQ(nrm.scan.normals.size(), 3u);
  EXPECT_TRUE(nrm.scan.colours.empty());
  auto pts = readText(dir, "c.pts", "2\n0 0 0 12 1 2 3\n100 100 0 12 4 5 6\n");
  ASSERT_EQ(pts.scan.points.size(), 2u);
  EXPECT_EQ(pts.scan.colours[1][2], 6);
}

TEST(ScanIo, VtkLegacyAsciiClassicVersion5AndBinary) {
  TempDir dir;
  const std::string pts = "POINTS 4 float\n0 0 0 100 0 0\n100 100 0 0 100 0\n";
  auto classic = readText(dir, "a.vtk",
                          "# vtk DataFile Version 3.0\nsquare\nASCII\nDATASET POLYDATA\n" + pts +
                              "POLYGONS 1 5\n4 0 1 2 3\nCELL_DATA 1\nSCALARS id int 1\nLOOKUP_TABLE default\n7\n"
                              "POINT_DATA 4\nNORMALS n float\n0 0 1 0 0 1 0 0 1 0 0 1\n"
                              "TEXTURE_COORDINATES t 2 float\n0 0 1 0 1 1 0 1\n");
  EXPECT_EQ(classic.format, "VTK legacy ASCII polydata");
  expectSquareGeometry(classic.scan);
  EXPECT_EQ(classic.scan.texcoords.size(), 4u);
  EXPECT_EQ(classic.scan.normals.size(), 4u);
  auto v5 = readText(dir, "b.vtk",
                     "# vtk DataFile Version 5.1\nsquare\nASCII\nDATASET POLYDATA\n" + pts +
                         "POLYGONS 3 6\nOFFSETS vtktypeint64\n0 3 6\nCONNECTIVITY vtktypeint64\n0 1 2 0 2 3\n");
  expectSquareGeometry(v5.scan);
  std::string bin = "# vtk DataFile Version 3.0\nsquare\nBINARY\nDATASET POLYDATA\nPOINTS 4 float\n";
  const float p[4][3] = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  for (auto& v : p)
    for (float c : v) putBig(bin, c);
  bin += "\nPOLYGONS 2 8\n";
  for (int32_t i : {3, 0, 1, 2, 3, 0, 2, 3}) putBig(bin, i);
  bin += "\nPOINT_DATA 4\nCOLOR_SCALARS c 3\n";
  for (int i = 0; i < 12; ++i) bin.push_back(char(i * 20));
  bin += "\n";
  write(dir / "c.vtk", bin);
  auto b = readScan(dir / "c.vtk");
  EXPECT_EQ(b.format, "VTK legacy binary polydata");
  expectSquareGeometry(b.scan);
  ASSERT_EQ(b.scan.colours.size(), 4u);
  EXPECT_EQ(b.scan.colours[1][0], 60);
}

TEST(ScanIo, UnitsAreGuessedFromAHeadsSizeOrTaken) {
  TempDir dir;
  const std::string metres = "0 0 0\n0.16 0 0\n0 0.22 0.1\n";
  auto m = readText(dir, "m.xyz", metres);
  EXPECT_EQ(m.units, LengthUnit::Metre);
  EXPECT_TRUE(m.unitsGuessed);
  EXPECT_NEAR(m.scan.points[1].x, 160.0f, 1e-3f);
  EXPECT_NE(m.unitsReason.find("metre"), std::string::npos) << m.unitsReason;
  auto cm = readText(dir, "cm.xyz", "0 0 0\n16 0 0\n0 22 10\n");
  EXPECT_EQ(cm.units, LengthUnit::Centimetre);
  ScanReadOptions given;
  given.units = LengthUnit::Millimetre;
  auto mm = readText(dir, "given.xyz", metres, given);
  EXPECT_FALSE(mm.unitsGuessed);
  EXPECT_NEAR(mm.scan.points[1].x, 0.16f, 1e-6f);
  EXPECT_EQ(parseUnit("Metres"), LengthUnit::Metre);
  EXPECT_FALSE(parseUnit("furlongs"));
}

TEST(ScanIo, TheCyberwareScanReadsWithItsTexture) {
  THEAD_REQUIRE_SHARED_DATA(path, "scans/fran_cut.vtk");
  auto r = readScan(path);
  EXPECT_EQ(r.scan.points.size(), 2205u);
  EXPECT_EQ(r.scan.triangles.size(), 4224u);
  EXPECT_EQ(r.scan.texcoords.size(), 2205u);
  EXPECT_EQ(r.scan.texture.filename(), "fran_cut.png");
  EXPECT_EQ(r.units, LengthUnit::Metre);
  auto [lo, hi] = r.scan.bounds();
  const glm::vec3 size = hi - lo;
  EXPECT_GT(std::max({size.x, size.y, size.z}), 150.0f);  // a face, in mm
  EXPECT_LT(std::max({size.x, size.y, size.z}), 400.0f);
}

TEST(ScanIo, BadFilesAreClearErrorsNamingTheFileAndThePlace) {
  TempDir dir;
  struct Case {
    const char* name;
    std::string bytes;
    const char* expect;  ///< part of the message
  };
  std::string truncated =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  for (int i = 0; i < 5; ++i) putLittle(truncated, 1.0f);
  const std::vector<Case> cases{
      {"trunc.ply", truncated, "too short to hold"},
      {"header.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "no x, y and z"},
      {"wrong.ply", "plyx\n", "must start with the line \"ply\""},
      {"nan.obj", "v 0 0 0\nv nan 0 0\nv 1 1 1\nf 1 2 3\n", "nan.obj:2: x is not a finite number"},
      {"empty.xyz", "# nothing\n", "no points"},
      {"missing.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n", "missing.obj:4: a face names vertex 9 of 3"},
      {"missing.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n3 0 1 5\n", "missing.off:6: face 0 names vertex 5 of 3"},
      {"missing.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n3 0 1 3\n",
       "missing.ply:13: face 0 names vertex 3 of 3"},
      {"huge.off", "OFF\n999999999 0 0\n0 0 0\n", "more than the"},
      {"badpcd.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nPOINTS 1\nDATA ascii\n1 2\n", "no x, y and z fields"},
      {"polys.vtk",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 1 1 0\n"
       "POLYGONS 1 4\n3 0 1 7\n",
       "cell 0 names point 7 of 3"},
      {"grid.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n", "scans are read from POLYDATA"},
      {"cut.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0\n",
       "too short to hold"},
      {"point.xyz", "5 5 5\n5 5 5\n", "at one place"},
      {"scan.dxf", "0\nSECTION\n", "unknown scan format"},
      {"short.stl", std::string(80, 'x') + std::string("\x05\0\0\0", 4), "too short to hold them"},
  };
  for (const auto& c : cases) {
    std::string m = errorOf(dir, c.name, c.bytes);
    EXPECT_NE(m.find(c.name), std::string::npos) << c.name << ": " << m;
    EXPECT_NE(m.find(c.expect), std::string::npos) << c.name << ": " << m;
  }
  EXPECT_THROW(readScan(dir / "absent.ply"), thead::core::IoError);
}
