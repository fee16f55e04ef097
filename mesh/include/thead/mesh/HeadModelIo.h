#pragma once
// A head model folder: model.json (the hierarchy, grids and landmarks; thead-head-model
// format, versioned) and one OBJ per part (polygons kept as quads, texture coordinates per
// vertex), read and written through OpenMesh so any mesh tool opens the parts.

#include <filesystem>

#include "thead/model/HeadModel.h"

namespace thead::mesh {

/// Reads a model folder. Throws core::IoError for a missing file, core::DataError (naming the
/// file) for a malformed description, a model of another version, or a part file that does not
/// match its description. The model is validated (HeadModel::problem) before it is returned.
core::HeadModel readHeadModel(const std::filesystem::path& dir);

/// Reads one part's OBJ into part's vertices, texture coordinates and polygons (the file checked
/// first: three numbers a vertex, every face corner an existing vertex; OpenMesh's reader trusts
/// its input). readHeadModel reads each part so and matches it against its description. Throws
/// core::IoError for a missing file, core::DataError naming the line.
void readPartMesh(core::HeadPart& part, const std::filesystem::path& path);

/// Writes a model folder (made if needed): model.json and PART.obj for each part. Files are
/// written beside their final names and renamed into place. Throws core::IoError.
void writeHeadModel(const core::HeadModel& model, const std::filesystem::path& dir);

/// The generic model shipped with the project (resources/model/generic), found beside the
/// executable's install or in the source tree. Throws core::IoError if it can't be found.
std::filesystem::path genericHeadModelDir();

/// The head a session's talent has: SESSION/head when it holds a model (a head fitted to the
/// talent's scan, thead scan fit -o SESSION/head), else the generic head.
std::filesystem::path sessionHeadDir(const std::filesystem::path& sessionDir);

/// The head a talent model was built on: MODEL/head when the model has one, else the generic
/// head (genericHeadModelDir).
std::filesystem::path modelHeadDir(const std::filesystem::path& modelDir);

}  // namespace thead::mesh
