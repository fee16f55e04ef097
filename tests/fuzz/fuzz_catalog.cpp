// Fuzz target: a talent model damaged on disk -- its catalog (catalog.sqlite), its manifest
// (model.json) or a part's sample archive -- opened and read as the player, the apps and `thead
// db` read it, and edited once. The model is tests/fuzz/data/tiny-model (a one-sentence model of
// the virtual talent; how it was made in tests/fuzz/data/README.md). The first byte of the input
// says what is damaged:
//   'P'  the catalog patched: records of a 4-byte little-endian offset (modulo the file's size),
//        a length byte and that many bytes written there; a length of 0 cuts the file there
//   'S'  the catalog changed by SQL (the rest of the input, run before opening: values out of
//        range, rows missing, tables dropped)
//   'M'  model.json replaced by the rest
//   'A'  the mouth's sample archive replaced by the rest
//   else as 'P', the whole input the patches
// A bad model must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <sqlite3.h>

#include "FuzzSupport.h"
#include "thead/database/ClosureReview.h"
#include "thead/database/ModelDatabase.h"
#include "thead/synthesis/UnitSelection.h"

using namespace thead;
namespace fs = std::filesystem;

namespace {

std::string fileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The seed model's catalog, read once.
const std::string& seedCatalog() {
  static const std::string bytes = fileBytes(fs::path(THEAD_FUZZ_DIR) / "data/tiny-model/catalog.sqlite");
  return bytes;
}

/// scratch()/model: a fresh copy of the seed model.
fs::path freshModel() {
  const fs::path dir = fuzz::scratch() / "model";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::copy(fs::path(THEAD_FUZZ_DIR) / "data/tiny-model", dir, fs::copy_options::recursive);
  return dir;
}

std::string patched(std::string_view in) {
  std::string db = seedCatalog();
  size_t i = 0;
  while (i + 5 <= in.size() && !db.empty()) {
    uint32_t at = 0;
    for (int k = 0; k < 4; ++k) at |= static_cast<uint32_t>(static_cast<uint8_t>(in[i + k])) << (8 * k);
    const size_t len = static_cast<uint8_t>(in[i + 4]);
    i += 5;
    at %= db.size();
    if (len == 0) {
      db.resize(at);
      continue;
    }
    const size_t n = std::min({len, in.size() - i, db.size() - at});
    db.replace(at, n, in.substr(i, n));
    i += len;
  }
  return db;
}

void runSql(const fs::path& catalog, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(catalog.c_str(), &db) == SQLITE_OK) {
    sqlite3_limit(db, SQLITE_LIMIT_LENGTH, 1 << 20);  // no statement may build a huge value
    static long steps;
    steps = 0;  // nor run long: stopped after about ten million virtual-machine steps
    sqlite3_progress_handler(
        db, 1000, [](void*) { return ++steps > 10000 ? 1 : 0; }, nullptr);
    sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
  }
  sqlite3_close(db);
}

/// What the readers of a model ask of it: the player and synthesis (the selection tables, the
/// samples), the apps (frames, segments, masks, history), thead db (statistics, the integrity
/// check), and one edit with its undo.
void readEverything(const fs::path& dir) {
  (void)core::ModelDatabase::checkCatalog(dir);
  core::ModelDatabase db = core::ModelDatabase::open(dir);
  (void)db.checkIntegrity();
  (void)db.statistics().text();
  (void)db.camera();
  const std::vector<core::ModelSentence> sentences = db.sentences();
  for (const auto& s : sentences) (void)db.segments(s.id);
  const std::vector<core::ModelFrame> frames = db.frames();
  for (const auto& p : db.parts())
    for (size_t i = 0; i < frames.size() && i < 3; ++i) {
      (void)db.sample(p.name, frames[i].id);
      (void)db.sampleOrigin(p.name, frames[i].id);
      (void)db.samplePsnr(p.name, frames[i].id);
    }
  for (const auto& m : db.masks()) (void)db.maskAlpha(m.part);
  (void)db.expressions();
  (void)db.acoustics();
  (void)db.history();
  (void)core::SelectionDatabase::fromModel(db);
  (void)core::reviewClosures(db);
  if (!sentences.empty()) {
    db.discard(sentences.front().id, {0, 1}, "fuzz");
    db.undo();
  }
}

}  // namespace

THEAD_FUZZ_TARGET(catalog) {
  const std::string_view in = fuzz::asText(data, size);
  const fs::path dir = freshModel();
  const char mode = in.empty() ? 'P' : in[0];
  const std::string_view rest = in.empty() ? in : in.substr(1);
  switch (mode) {
    case 'P':
      fuzz::writeScratch("model/catalog.sqlite", patched(rest));
      break;
    case 'S':
      runSql(dir / "catalog.sqlite", std::string(rest));
      break;
    case 'M':
      fuzz::writeScratch("model/model.json", rest);
      break;
    case 'A':
      fuzz::writeScratch("model/parts/mouth.samples", rest);
      break;
    default:
      fuzz::writeScratch("model/catalog.sqlite", patched(in));
      break;
  }
  fuzz::expectClean([&] { readEverything(dir); });
  return 0;
}
