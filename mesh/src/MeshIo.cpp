// Mesh files through OpenMesh (its headers are confined to this file).
#include "thead/mesh/MeshIo.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "thead/base/Error.h"

namespace thead::mesh {
namespace {
using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;
using core::DataError;
using core::ErrorContext;
using core::IoError;
}  // namespace

TriangleMesh readMesh(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw IoError("mesh file not found", ErrorContext::inFile(path));
  OMesh om;
  om.request_vertex_texcoords2D();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexTexCoord;
  if (!OpenMesh::IO::read_mesh(om, path.string(), opt))
    throw DataError("cannot read a mesh from this file (OBJ, PLY or OFF expected)", ErrorContext::inFile(path));
  TriangleMesh m;
  m.vertices.reserve(om.n_vertices());
  for (auto v : om.vertices()) {
    auto p = om.point(v);
    m.vertices.emplace_back(p[0], p[1], p[2]);
  }
  if (opt.check(OpenMesh::IO::Options::VertexTexCoord))
    for (auto v : om.vertices()) {
      auto t = om.texcoord2D(v);
      m.texcoords.emplace_back(t[0], t[1]);
    }
  for (auto f : om.faces()) {
    std::array<uint32_t, 3> tri{};
    int k = 0;
    for (auto v : om.fv_range(f)) {
      if (k < 3) tri[k] = static_cast<uint32_t>(v.idx());
      ++k;
    }
    if (k == 3) m.triangles.push_back(tri);
  }
  if (m.vertices.empty()) throw DataError("mesh has no vertices", ErrorContext::inFile(path));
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
