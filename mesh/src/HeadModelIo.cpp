// Head model folders: OBJ parts through OpenMesh's polygon mesh, the description as JSON.
#include "thead/mesh/HeadModelIo.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"

#ifndef THEAD_RESOURCE_DIR
#define THEAD_RESOURCE_DIR ""
#endif

namespace thead::mesh {
namespace {
using PMesh = OpenMesh::PolyMesh_ArrayKernelT<>;
using core::DataError;
using core::ErrorContext;
using core::IoError;

/// OpenMesh reports every file it writes on its log stream: keep the terminal quiet.
void quietOpenMesh() {
  static const bool once = [] {
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)once;
}

void writePart(const core::HeadPart& part, const std::filesystem::path& path) {
  quietOpenMesh();
  PMesh om;
  om.request_vertex_texcoords2D();
  std::vector<PMesh::VertexHandle> h;
  for (size_t i = 0; i < part.vertices.size(); ++i) {
    const auto& v = part.vertices[i];
    h.push_back(om.add_vertex(PMesh::Point(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z))));
    om.set_texcoord2D(
        h.back(), PMesh::TexCoord2D(static_cast<float>(part.texcoords[i].x), static_cast<float>(part.texcoords[i].y)));
  }
  for (size_t f = 0; f < part.faces.size(); ++f) {
    std::vector<PMesh::VertexHandle> fh;
    for (int v : part.faces[f]) fh.push_back(h[v]);
    if (!om.add_face(fh).is_valid())
      throw DataError("part \"" + part.name + "\" face " + std::to_string(f) + " makes a non-manifold mesh",
                      ErrorContext::inFile(path));
  }
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexTexCoord;
  std::filesystem::path tmp = path;
  tmp += ".tmp.obj";
  if (!OpenMesh::IO::write_mesh(om, tmp.string(), opt, 7))
    throw IoError("cannot write the part's mesh", ErrorContext::inFile(path));
  std::filesystem::rename(tmp, path);
  std::filesystem::path mtl = tmp;
  mtl.replace_extension(".mat");
  std::error_code ec;
  std::filesystem::remove(mtl, ec);  // OpenMesh may write a material file beside it
}

/// Checks a part's OBJ before OpenMesh reads it (its reader trusts the file: a vertex line
/// without coordinates, or a face pointing past the vertices, overran its arrays under the
/// fuzzer): every v line three numbers, every vt two or three, every face at least three
/// corners whose vertex and texture indices exist. Throws DataError naming the line.
void checkObj(const std::filesystem::path& path) {
  constexpr std::uintmax_t kMaxObjBytes = 64u << 20;  // a head part is a few kB; a scan is not read here
  std::error_code ec;
  if (std::filesystem::file_size(path, ec) > kMaxObjBytes)
    throw DataError("the part's mesh is larger than 64 MB: not a head model part", ErrorContext::inFile(path));
  std::ifstream in(path);
  if (!in) throw IoError("can't read the part's mesh", ErrorContext::inFile(path));
  std::string line;
  int number = 0;
  long long vertices = 0, texcoords = 0;
  auto bad = [&](const std::string& what) { throw DataError(what, ErrorContext::atLine(path, number)); };
  auto numbers = [](std::istringstream& ss) {
    int n = 0;
    double x;
    while (ss >> x) {
      if (!std::isfinite(x)) return -1;
      ++n;
    }
    return ss.eof() ? n : -1;  // something that is not a number: -1
  };
  while (std::getline(in, line)) {
    ++number;
    std::istringstream ss(line);
    std::string kind;
    if (!(ss >> kind) || kind[0] == '#') continue;
    if (kind == "v") {
      if (numbers(ss) != 3) bad("a vertex (v) needs three numbers (x y z)");
      ++vertices;
    } else if (kind == "vt") {
      if (const int n = numbers(ss); n != 2 && n != 3) bad("a texture coordinate (vt) needs two numbers (u v)");
      ++texcoords;
    } else if (kind == "f") {
      std::string corner;
      int corners = 0;
      while (ss >> corner) {
        ++corners;
        long long v = 0, t = 0;
        char slash = 0;
        std::istringstream cs(corner);
        if (!(cs >> v)) bad("a face corner \"" + corner + "\" is not a vertex index");
        if (cs >> slash && slash == '/' && cs.peek() != '/' && !(cs >> t))
          bad("a face corner \"" + corner + "\" is malformed");
        if (v < 0) v += vertices + 1;  // OBJ's relative indices
        if (t < 0) t += texcoords + 1;
        if (v < 1 || v > vertices)
          bad("a face points at vertex " + corner + " of " + std::to_string(vertices) + " defined before it");
        if (t != 0 && (t < 1 || t > texcoords))
          bad("a face points at texture coordinate " + corner + " of " + std::to_string(texcoords));
      }
      if (corners < 3) bad("a face needs at least three corners");
    }
  }
}

}  // namespace

void readPartMesh(core::HeadPart& part, const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw IoError("part mesh not found", ErrorContext::inFile(path));
  checkObj(path);
  quietOpenMesh();
  PMesh om;
  om.request_vertex_texcoords2D();
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexTexCoord;
  if (!OpenMesh::IO::read_mesh(om, path.string(), opt))
    throw DataError("cannot read the part's mesh", ErrorContext::inFile(path));
  part.vertices.clear();
  part.texcoords.clear();
  part.faces.clear();
  for (auto v : om.vertices()) {
    auto p = om.point(v);
    part.vertices.emplace_back(p[0], p[1], p[2]);
    if (opt.check(OpenMesh::IO::Options::VertexTexCoord)) {
      auto t = om.texcoord2D(v);
      part.texcoords.emplace_back(t[0], t[1]);
    }
  }
  if (!opt.check(OpenMesh::IO::Options::VertexTexCoord))
    throw DataError("the part's mesh has no texture coordinates", ErrorContext::inFile(path));
  for (auto f : om.faces()) {
    std::vector<int> poly;
    for (auto v : om.fv_range(f)) poly.push_back(v.idx());
    part.faces.push_back(std::move(poly));
  }
}

void writeHeadModel(const core::HeadModel& model, const std::filesystem::path& dir) {
  if (auto p = model.problem()) throw DataError("cannot write an invalid head model: " + *p, ErrorContext::inFile(dir));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create the model folder: " + ec.message(), ErrorContext::inFile(dir));
  for (const auto& p : model.parts) writePart(p, dir / (p.name + ".obj"));
  core::writeTextFile(dir / "model.json", model.describeJson());
}

core::HeadModel readHeadModel(const std::filesystem::path& dir) {
  const std::filesystem::path desc = dir / "model.json";
  if (!std::filesystem::exists(desc))
    throw IoError("not a head model folder (no model.json)", ErrorContext::inFile(dir));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(core::readTextFile(desc).utf8);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed model description: ") + e.what(), ErrorContext::inFile(desc));
  }
  core::HeadModel m;
  try {
    if (!core::jsonFormatIs(j, "thead-head-model"))
      throw DataError("not a thead head model description", ErrorContext::inFile(desc));
    int version = core::jsonWhole<int>(j.at("version"));
    if (version != core::HeadModel::kVersion)
      throw DataError("the head model is of version " + std::to_string(version) + "; this program reads version " +
                          std::to_string(core::HeadModel::kVersion),
                      ErrorContext::inFile(desc));
    m.name = j.value("name", "unnamed");
    m.units = j.value("units", "mm");
    for (const auto& o : j.at("parts")) {
      core::HeadPart p;
      p.name = o.at("name").get<std::string>();
      p.parent = o.value("parent", "");
      p.role = o.value("role", "");
      if (o.contains("grid")) {
        p.grid =
            core::RingGrid{core::jsonWhole<int>(o["grid"].at("rings")), core::jsonWhole<int>(o["grid"].at("segments"))};
        p.closedOpening = o["grid"].value("opening", false);
      }
      std::string file = o.value("file", p.name + ".obj");
      if (file.find('/') != std::string::npos || file.find("..") != std::string::npos)
        throw DataError("part file \"" + file + "\" must be a plain name in the model folder",
                        ErrorContext::inFile(desc));
      readPartMesh(p, dir / file);
      if (o.contains("vertices") && core::jsonWhole<size_t>(o["vertices"]) != p.vertices.size())
        throw DataError("part \"" + p.name + "\": the description says " +
                            std::to_string(core::jsonWhole<size_t>(o["vertices"])) + " vertices, the mesh has " +
                            std::to_string(p.vertices.size()),
                        ErrorContext::inFile(dir / file));
      m.parts.push_back(std::move(p));
    }
    for (const auto& o : j.at("landmarks")) {
      core::Landmark l;
      l.name = o.at("name").get<std::string>();
      l.part = o.at("part").get<std::string>();
      auto pos = o.at("position_mm");
      l.position = {pos.at(0).get<double>(), pos.at(1).get<double>(), pos.at(2).get<double>()};
      l.vertex = core::jsonWholeOr<int>(o, "vertex", -1);
      l.description = o.value("description", "");
      m.landmarks.push_back(std::move(l));
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed model description: ") + e.what(), ErrorContext::inFile(desc));
  }
  if (auto p = m.problem()) throw DataError("invalid head model: " + *p, ErrorContext::inFile(dir));
  return m;
}

std::filesystem::path genericHeadModelDir() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("THEAD_RESOURCES"))
    candidates.emplace_back(std::filesystem::path(env) / "model/generic");
  if (*THEAD_RESOURCE_DIR) candidates.emplace_back(std::filesystem::path(THEAD_RESOURCE_DIR) / "model/generic");
  for (const auto& c : candidates)
    if (std::filesystem::exists(c / "model.json")) return c;
  throw IoError(
      "the generic head model is missing (resources/model/generic; set THEAD_RESOURCES to the resources folder)");
}

std::filesystem::path sessionHeadDir(const std::filesystem::path& sessionDir) {
  std::error_code ec;
  const auto head = sessionDir / "head";
  if (std::filesystem::is_regular_file(head / "model.json", ec)) return head;
  return genericHeadModelDir();
}

std::filesystem::path modelHeadDir(const std::filesystem::path& modelDir) {
  const std::filesystem::path own = modelDir / "head";
  return std::filesystem::exists(own / "model.json") ? own : genericHeadModelDir();
}

}  // namespace thead::mesh
