#pragma once
// What TalkingHead::open (TalkingHead.cpp) reads from a large model's catalog (all its frames and the unit
// selection database built from them), kept in one binary file outside the model, keyed by the
// catalog's change token (ModelDatabase::changeToken): a later open of the same catalog contents
// maps the file instead of reading a million rows from SQLite (issue 30).
//
// Where: $THEAD_CACHE_DIR, else $XDG_CACHE_HOME/thead, else $HOME/.cache/thead; one file a model
// folder (by its absolute path), the folder kept under $THEAD_CACHE_LIMIT_MB (default 8192) by
// removing the least recently used. Only models of at least $THEAD_OPEN_CACHE_MIN_FRAMES frames
// (default 100,000: below it SQLite reads in well under a second) are cached;
// THEAD_OPEN_CACHE=off turns it off.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "thead/database/ModelDatabase.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core::opencache {

struct Contents {
  std::vector<ModelFrame> frames;  ///< ModelDatabase::frames()
  SelectionDatabase selection;     ///< SelectionDatabase::fromModel(model, frames)
};

/// The cache file of a model folder; empty when caching is off or there is no cache folder.
std::filesystem::path fileFor(const std::filesystem::path& model);
/// The frames at and above which a model is cached.
int64_t minFrames();

/// The checksum the file ends with (8 bytes, little-endian) over all before it: a 64-bit mix of
/// the bytes at memory speed that finds damage (no defence against someone who means harm).
uint64_t checksum(const uint8_t* data, size_t size);

/// The contents kept for this token, if the file holds them (a file of another token, another
/// format or damaged: nothing).
std::optional<Contents> read(const std::filesystem::path& file, int64_t token);
/// Keeps the contents for the token (written beside and renamed into place, so a reader never
/// sees half a file), then trims the cache folder. Failing to write is not an error: the next
/// open reads the catalog again.
void write(const std::filesystem::path& file, int64_t token, const Contents& contents);

}  // namespace thead::core::opencache
