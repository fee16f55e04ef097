// Mesh files: read by the scan readers (ScanIo.h), written through OpenMesh (its headers are
// confined to this file).
#include "thead/mesh/MeshIo.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "thead/base/Error.h"
#include "thead/mesh/ScanIo.h"

namespace thead::mesh {
namespace {
using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;
using core::DataError;
using core::ErrorContext;
using core::IoError;
}  // namespace

TriangleMesh readMesh(const std::filesystem::path& path) {
  // The project's scan readers (every index checked; OpenMesh's readers trust their input).
  ScanReadOptions o;
  o.units = LengthUnit::Millimetre;  // positions as the file has them
  Scan s = readScan(path, o).scan;
  if (!s.isMesh()) throw DataError("the file holds points but no faces: not a mesh", ErrorContext::inFile(path));
  TriangleMesh m;
  m.vertices = std::move(s.points);
  m.triangles = std::move(s.triangles);
  m.texcoords = std::move(s.texcoords);
  return m;
}

void writeMesh(const TriangleMesh& mesh, const std::filesystem::path& path) {
  if (auto p = mesh.problem()) throw DataError("cannot write an invalid mesh: " + *p, ErrorContext::inFile(path));
  OMesh om;
  std::vector<OMesh::VertexHandle> handles;
  handles.reserve(mesh.vertices.size());
  bool tex = !mesh.texcoords.empty();
  if (tex) om.request_vertex_texcoords2D();
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    handles.push_back(om.add_vertex(OMesh::Point(v.x, v.y, v.z)));
    if (tex) om.set_texcoord2D(handles.back(), OMesh::TexCoord2D(mesh.texcoords[i].x, mesh.texcoords[i].y));
  }
  for (const auto& t : mesh.triangles) {
    auto f = om.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
    if (!f.is_valid()) throw DataError("mesh is not a manifold OpenMesh can store", ErrorContext::inFile(path));
  }
  OpenMesh::IO::Options opt;
  if (tex) opt += OpenMesh::IO::Options::VertexTexCoord;
  if (!OpenMesh::IO::write_mesh(om, path.string(), opt))
    throw IoError("cannot write mesh (unknown extension or unwritable folder)", ErrorContext::inFile(path));
}

}  // namespace thead::mesh
