#pragma once
// Internal: a model's manifest (model.json) read as JSON, for the programs that rewrite it.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core {

/// The manifest's JSON in its keys' order. Throws DataError naming the file when it is no JSON,
/// IoError when it cannot be read.
inline nlohmann::ordered_json readManifestJson(const std::filesystem::path& manifest) {
  try {
    return nlohmann::ordered_json::parse(readTextFile(manifest).utf8);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed model manifest: ") + e.what(), ErrorContext::inFile(manifest));
  }
}

}  // namespace thead::core
