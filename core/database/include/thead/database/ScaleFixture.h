#pragma once
// A real talent model grown to a given number of frames, for the scale benchmarks (bench/
// ScaleBench.cpp): the source model's sentences repeated, each copy's features moved a little so
// that no two copies tie in unit selection, its samples the source's own (their archives
// repeated, so a copy decodes to the source's pictures). The copies carry no base-face crops, as a
// studio model keeps them for minutes of its recordings, not hours (BuildModelOptions::
// baseMinutes); the source's stay. Never used by synthesis or the apps.

#include <cstdint>
#include <filesystem>

#include "thead/base/Progress.h"

namespace thead::core {

struct GrowModelOptions {
  /// Frames of the grown model; at least the source's (default 100,000). The last copy is cut
  /// at a sentence's end, so the grown model may be a sentence short of it.
  int64_t frames = 100000;
  /// Each copied geometric feature and PCA coefficient is moved by a uniform amount of up to
  /// this share of its standard deviation over the source's frames (default 0.05).
  double perturbation = 0.05;
  uint32_t seed = 1;  ///< of the perturbations
  bool isValid() const { return frames > 0 && perturbation >= 0 && perturbation <= 1; }
};

struct GrowModelResult {
  int64_t frames = 0;
  int sentences = 0;
  int copies = 0;  ///< of the source's sentences, the source itself counted (the last may be partial)
  int64_t catalogBytes = 0, archiveBytes = 0;
  bool cancelled = false;
};

/// Writes to target (a new folder, or one this function grew before: replaced) the model at
/// source grown to options.frames. The copies' sentences are named "ID~K" (K = 1, 2, ...), their
/// frame ids follow the source's, and the derived tables (feature weights, viseme distances, the
/// lookup) are recomputed over all of them; history is empty. Throws IoError / DataError naming
/// the file (a source that is no model, a target that exists and is no grown model).
GrowModelResult growModel(const std::filesystem::path& source, const std::filesystem::path& target,
                          const GrowModelOptions& options, ProgressSink& progress);

}  // namespace thead::core
