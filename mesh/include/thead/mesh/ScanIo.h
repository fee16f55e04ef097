#pragma once
// Reading scans in the formats scanners and their users write, by the project's own readers
// (every count and index checked against the file before it is used): PLY (ASCII, binary both
// endians), OBJ (+ its MTL's texture), OFF (and COFF/NOFF), STL (ASCII and binary), PCD (ascii,
// binary, binary_compressed), XYZ/ASC/PTS/TXT point lists, VTK legacy polydata (ASCII and
// binary). Units are given or guessed from the size of a head.

#include <filesystem>
#include <optional>
#include <string>

#include "thead/base/Progress.h"
#include "thead/mesh/Scan.h"

namespace thead::mesh {

struct ScanReadOptions {
  /// The file's length unit; nullopt: guessed from the scan's size (a head is 100-400 mm across).
  std::optional<LengthUnit> units;
  /// Largest number of points accepted (a guard against a count that would exhaust memory).
  size_t maxPoints = 50'000'000;
  bool isValid() const { return maxPoints > 0; }
};

struct ScanReadResult {
  Scan scan;                                  ///< in millimetres
  std::string format;                         ///< e.g. "PLY binary little-endian", "VTK legacy ASCII polydata"
  LengthUnit units = LengthUnit::Millimetre;  ///< the file's unit
  bool unitsGuessed = false;
  std::string unitsReason;         ///< one sentence: why these units (told to the user)
  size_t droppedPoints = 0;        ///< points marked missing (NaN) in a cloud that declares them (PCD not dense)
  double extentInFileUnits = 0.0;  ///< largest side of the bounding box, in the file's unit
};

/// Reads a scan (format from the extension, then the first bytes), converts it to mm. Throws
/// core::IoError when the file can't be read, core::DataError naming the file and the line (or
/// the byte, in binary files) for a malformed file: a wrong header, a truncated body, a point
/// that is not a number, an empty cloud, a face naming a missing point.
ScanReadResult readScan(const std::filesystem::path& path, const ScanReadOptions& options = {},
                        core::ProgressSink* progress = nullptr);

/// Reads a scan held in memory, as readScan does (name gives the format by its extension and
/// names the file in errors). For the fuzz target and for data that is not on disk.
ScanReadResult readScanFromMemory(const std::string& bytes, const std::filesystem::path& name,
                                  const ScanReadOptions& options = {}, core::ProgressSink* progress = nullptr);

/// Guesses the unit of a scan whose bounding box's largest side is extent (file units); reason
/// gets the sentence told to the user.
LengthUnit guessUnits(double extent, std::string* reason = nullptr);

/// Writes a scan as binary little-endian PLY (.ply) or ASCII PLY when ascii is set, with
/// whatever attributes it has; or as an OBJ (.obj) with texture coordinates. Files are written
/// beside their name and renamed into place. Throws core::IoError, core::DataError for an
/// invalid scan.
void writeScan(const Scan& scan, const std::filesystem::path& path, bool ascii = false);

}  // namespace thead::mesh
