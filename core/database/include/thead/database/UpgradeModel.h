#pragma once
// `thead db upgrade MODEL`: a model of an older format rewritten in this program's (issue 30).
// Version 1 kept a catalog row per sample (and per frame's cepstra); version 2 keeps a sentence's
// samples of a part, and its frames' cepstra, as one compact binary column (the PCA coefficients
// and cepstra to 8 bits over the sentence's range of each coefficient), about a fifth the size;
// version 3 keeps a sentence's frames as one such column too, their discards and segment-centre
// frames as small tables of their own, and range-codes every block (docs/database.md): a
// version-2 model's blocks are coded again, GRID s1's catalog a third of its version-2 size.

#include <cstdint>
#include <filesystem>

#include "thead/base/Progress.h"

namespace thead::core {

struct UpgradeModelOptions {
  /// Rewrite the catalog file after the conversion to give back the space the old rows held
  /// (SQLite's VACUUM: needs free disk about the catalog's new size). Default on.
  bool compact = true;
  bool isValid() const { return true; }
};

struct UpgradeModelResult {
  int fromVersion = 0, toVersion = 0;
  bool upgraded = false;  ///< false: the model was of this version already
  int64_t samples = 0;    ///< sample rows converted, all parts
  int64_t blocks = 0;     ///< sample blocks written (a sentence's samples of a part each)
  int64_t acousticFrames = 0;
  int64_t frames = 0;  ///< frame rows converted (from versions 1 and 2)
  int64_t catalogBytesBefore = 0, catalogBytesAfter = 0;
  bool cancelled = false;  ///< (nothing changed then)
};

/// Upgrades the model folder in place to ModelDatabase::kVersion. The catalog is converted in one
/// transaction and its derived tables recomputed from what it now keeps; the manifest is
/// rewritten after. A run interrupted anywhere leaves a model that this function upgrades when
/// run again, never one that a reader misreads. Throws IoError / DataError naming the file: no
/// model, a newer version than this program's, or rows that are damaged (nothing changed then).
UpgradeModelResult upgradeModel(const std::filesystem::path& model, const UpgradeModelOptions& options,
                                ProgressSink& progress);

}  // namespace thead::core
