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
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec("PRAGMA foreign_keys=ON");
}

Database::~Database() {
  if (db_) sqlite3_close(db_);
}

void Database::fail(const std::string& what) const {
  throw IoError(what + ": " + sqlite3_errmsg(db_), ErrorContext::inFile(path_));
}

void Database::exec(std::string_view sql) {
  char* err = nullptr;
  std::string s(sql);
  if (sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : "unknown error";
    sqlite3_free(err);
    throw IoError("model database: " + m + " (in: " + s.substr(0, 60) + ")", ErrorContext::inFile(path_));
  }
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
  if (b && n) std::memcpy(out.data(), b, out.size() * sizeof(float));
  return out;
}

}  // namespace thead::core::sql
