// Fuzz target: a talent's scan and its landmark file, as `thead scan` and the scan fitter read
// them (mesh/ScanIo.h, mesh/ScanLandmarks.h). The first byte picks the kind (its value modulo 9:
// .ply, .obj, .off, .stl, .pcd, .xyz, .vtk, landmarks .json, landmarks .csv), the rest is the
// file. A scan that reads is then checked (Scan::problem must hold none) and its normals made, as
// the fitter does. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "FuzzSupport.h"
#include "thead/mesh/ScanIo.h"
#include "thead/mesh/ScanLandmarks.h"

using namespace thead;

THEAD_FUZZ_TARGET(mesh) {
  if (size == 0) return 0;
  static const char* const kinds[] = {"scan.ply", "scan.obj", "scan.off",       "scan.stl",     "scan.pcd",
                                      "scan.xyz", "scan.vtk", "landmarks.json", "landmarks.csv"};
  const int kind = data[0] % 9;
  const std::string bytes(fuzz::asText(data + 1, size - 1));
  fuzz::expectClean([&] {
    if (kind >= 7) {
      (void)mesh::readLandmarkPairs(fuzz::writeScratch(kinds[kind], bytes), mesh::LengthUnit::Millimetre);
      return;
    }
    mesh::ScanReadOptions o;
    o.maxPoints = 1'000'000;  // a fuzzed count must not make the reader allocate gigabytes
    const auto r = mesh::readScanFromMemory(bytes, kinds[kind], o);
    if (r.scan.problem()) std::abort();  // the reader let an inconsistent scan through
    (void)r.scan.vertexNormals();
  });
  return 0;
}
