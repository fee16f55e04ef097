#pragma once
// Internal: a thin RAII layer over the SQLite C API; errors throw IoError naming the database.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <sqlite3.h>

namespace thead::core::sql {

class Statement;

class Database {
 public:
  /// How long a writer waits for another program's write transaction (ms).
  static constexpr int kBusyTimeoutMs = 10000;
  /// The most a connection that edits keeps of the catalog's pages in memory (KiB; SQLite's
  /// default, which every connection starts with, is 2 MiB): a technician's next edit of a large
  /// model finds the pages the last one read. Not at open: a bigger cache makes a reader that
  /// reads the catalog once slower (each page read into a newly allocated slot).
  static constexpr int kEditCacheKiB = 64 * 1024;
  /// The page size of a catalog this program creates or compacts, bytes: a sentence's blocks
  /// (0.3-3 kB) pack into 8-kB pages with a sixth of the space 4-kB pages leave empty.
  static constexpr int kPageSize = 8192;
  /// Opens (create: or creates) a database file, in WAL mode with full syncs and foreign keys.
  Database(const std::filesystem::path& path, bool create);
  ~Database();
  Database(Database&& o) noexcept : db_(o.db_), path_(std::move(o.path_)) { o.db_ = nullptr; }
  Database& operator=(Database&&) = delete;
  Database(const Database&) = delete;

  void exec(std::string_view sql);
  /// BEGIN IMMEDIATE: waits up to kBusyTimeoutMs for another program's write to end, then throws
  /// IoError saying that another program is changing the model.
  void beginWrite();
  /// SQLite's data_version: changes when another connection (another program) has committed.
  int64_t dataVersion() const;
  Statement prepare(std::string_view sql);
  int64_t lastInsertId() const { return sqlite3_last_insert_rowid(db_); }
  int changes() const { return sqlite3_changes(db_); }
  const std::filesystem::path& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const;
  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
};

class Statement {
 public:
  Statement(Database& db, std::string_view sql);
  ~Statement();
  Statement(Statement&& o) noexcept : db_(o.db_), st_(o.st_), row_(o.row_) { o.st_ = nullptr; }
  Statement(const Statement&) = delete;

  Statement& bind(int i, int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Statement& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
  Statement& bindBlob(int i, const void* data, size_t bytes);
  Statement& bindNull(int i);
  /// Steps once: true when a row is ready.
  bool step();
  /// Whether the last step() gave a row.
  bool hasRow() const { return row_; }
  /// Steps to the end (a statement without rows), then resets for reuse.
  void run();
  void reset();

  int64_t integer(int col) const { return sqlite3_column_int64(st_, col); }
  double real(int col) const { return sqlite3_column_double(st_, col); }
  bool isNull(int col) const { return sqlite3_column_type(st_, col) == SQLITE_NULL; }
  std::string text(int col) const;
  std::vector<float> floats(int col) const;
  /// A blob column's bytes (nullptr for an empty blob or NULL) and its size.
  const void* blob(int col, int* bytes) const {
    *bytes = sqlite3_column_bytes(st_, col);
    return sqlite3_column_blob(st_, col);
  }

 private:
  Database* db_;
  sqlite3_stmt* st_ = nullptr;
  bool row_ = false;
};

/// A transaction: committed by commit(), rolled back if destroyed before.
class Transaction {
 public:
  explicit Transaction(Database& db) : db_(db) { db_.beginWrite(); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    db_.exec("COMMIT");
    done_ = true;
  }

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace thead::core::sql
