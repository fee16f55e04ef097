#include "Sqlite.h"

#include <cstring>

#include "thead/base/Error.h"

namespace thead::core::sql {

Database::Database(const std::filesystem::path& path, bool create) : path_(path) {
  int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX | (create ? SQLITE_OPEN_CREATE : 0);
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    std::string m = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw IoError("cannot open the model database: " + m, ErrorContext::inFile(path));
  }
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
  try {
    if (create) exec("PRAGMA page_size=" + std::to_string(kPageSize));  // (a new file's: before WAL)
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=FULL");
    exec("PRAGMA foreign_keys=ON");
  } catch (...) {  // a damaged file: the connection is closed (no destructor runs for it)
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() {
  if (db_) sqlite3_close(db_);
}

namespace {
/// What to check when SQLite could not write: the disk.
std::string writeHint(sqlite3* db) {
  const int code = sqlite3_errcode(db) & 0xff;
  if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB)
    return " (the catalog is damaged: thead db check MODEL describes it; restore the model from a copy)";
  return code == SQLITE_FULL || code == SQLITE_IOERR
             ? " (is the disk full, or the model's folder not writable? nothing of the failed edit was kept)"
             : "";
}
}  // namespace

void Database::fail(const std::string& what) const {
  throw IoError(what + ": " + sqlite3_errmsg(db_) + writeHint(db_), ErrorContext::inFile(path_));
}

void Database::exec(std::string_view sql) {
  char* err = nullptr;
  std::string s(sql);
  if (sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : "unknown error";
    sqlite3_free(err);
    throw IoError("model database: " + m + " (in: " + s.substr(0, 60) + ")" + writeHint(db_),
                  ErrorContext::inFile(path_));
  }
}

void Database::beginWrite() {
  const int r = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
  if (r == SQLITE_OK) return;
  if (r == SQLITE_BUSY)
    throw IoError("another program is changing the model (waited " + std::to_string(kBusyTimeoutMs / 1000) +
                      " s for it to finish its edit): try again",
                  ErrorContext::inFile(path_));
  fail("model database: cannot start an edit");
}

int64_t Database::dataVersion() const {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "PRAGMA data_version", -1, &st, nullptr) != SQLITE_OK) fail("model database");
  const int64_t v = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
  sqlite3_finalize(st);
  return v;
}

Statement Database::prepare(std::string_view sql) { return Statement(*this, sql); }

Statement::Statement(Database& db, std::string_view sql) : db_(&db) {
  if (sqlite3_prepare_v2(db.handle(), sql.data(), static_cast<int>(sql.size()), &st_, nullptr) != SQLITE_OK)
    db.fail("model database: bad statement \"" + std::string(sql.substr(0, 60)) + "\"");
}

Statement::~Statement() {
  if (st_) sqlite3_finalize(st_);
}

Statement& Statement::bind(int i, int64_t v) {
  sqlite3_bind_int64(st_, i, v);
  return *this;
}
Statement& Statement::bind(int i, double v) {
  sqlite3_bind_double(st_, i, v);
  return *this;
}
Statement& Statement::bind(int i, std::string_view v) {
  sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}
Statement& Statement::bindBlob(int i, const void* data, size_t bytes) {
  sqlite3_bind_blob(st_, i, data, static_cast<int>(bytes), SQLITE_TRANSIENT);
  return *this;
}
Statement& Statement::bindNull(int i) {
  sqlite3_bind_null(st_, i);
  return *this;
}

bool Statement::step() {
  int r = sqlite3_step(st_);
  row_ = r == SQLITE_ROW;
  if (r == SQLITE_ROW) return true;
  if (r == SQLITE_DONE) return false;
  db_->fail("model database: a statement failed");
}

void Statement::run() {
  while (step()) {
  }
  reset();
}

void Statement::reset() {
  row_ = false;
  sqlite3_reset(st_);
  sqlite3_clear_bindings(st_);
}

std::string Statement::text(int col) const {
  const unsigned char* t = sqlite3_column_text(st_, col);
  return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
}

std::vector<float> Statement::floats(int col) const {
  const void* b = sqlite3_column_blob(st_, col);
  int n = sqlite3_column_bytes(st_, col);
  std::vector<float> out(static_cast<size_t>(n) / sizeof(float));
  if (b && !out.empty()) std::memcpy(out.data(), b, out.size() * sizeof(float));
  return out;
}

}  // namespace thead::core::sql
