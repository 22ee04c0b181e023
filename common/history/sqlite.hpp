// A thin RAII layer over the SQLite C API: a connection and prepared statements, with errors
// that say which statement failed and why. Nothing more: SQL stays visible where it is used.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sprayd::history {

/// A failed SQLite call; `code` is the extended result code (SQLITE_FULL, SQLITE_BUSY, ...).
class DbError : public std::runtime_error {
  public:
    DbError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
    int code() const { return code_; }
    /// The primary code (SQLITE_IOERR for SQLITE_IOERR_WRITE, ...).
    int primary() const { return code_ & 0xFF; }

  private:
    int code_;
};

class Db {
  public:
    Db() = default;
    /// Opens `path` with sqlite3_open_v2 `flags`. Throws DbError naming the file.
    Db(const std::string& path, int flags);
    ~Db();
    Db(Db&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }
    Db& operator=(Db&& o) noexcept;
    Db(const Db&) = delete;
    Db& operator=(const Db&) = delete;

    sqlite3* get() const { return db_; }
    explicit operator bool() const { return db_ != nullptr; }
    /// Runs one or more statements without results. Throws DbError.
    void exec(std::string_view sql);
    /// The first column of the first row of `sql` as text ("" for none).
    std::string scalar_text(std::string_view sql);
    std::int64_t scalar_int(std::string_view sql);
    void close();

  private:
    sqlite3* db_ = nullptr;
};

class Stmt {
  public:
    Stmt() = default;
    Stmt(const Db& db, std::string_view sql);
    ~Stmt();
    Stmt(Stmt&& o) noexcept : st_(o.st_), db_(o.db_) { o.st_ = nullptr; }
    Stmt& operator=(Stmt&& o) noexcept;
    Stmt(const Stmt&) = delete;
    Stmt& operator=(const Stmt&) = delete;

    Stmt& bind(int i, std::int64_t v);
    Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
    Stmt& bind(int i, double v);
    Stmt& bind(int i, std::string_view v);
    Stmt& bind_null(int i);
    /// The text, or NULL when there is none: an optional field is always bound, so that no
    /// value of an earlier row can stay behind in it.
    Stmt& bind_or_null(int i, const std::optional<std::string>& v);
    Stmt& bind_real_or_null(int i, const std::optional<double>& v) {
        return v ? bind(i, *v) : bind_null(i);
    }
    Stmt& bind_int_or_null(int i, const std::optional<int>& v) {
        return v ? bind(i, *v) : bind_null(i);
    }
    /// Steps once: true while there is a row. Throws DbError, after a reset that also clears
    /// the bindings (the next use starts from nothing, however this one ended).
    bool step();
    /// Steps a statement without rows to its end and resets it; the rows it changed (an
    /// INSERT OR IGNORE that ignored its row changed 0).
    int run();
    void reset();

    int columns() const { return sqlite3_column_count(st_); }
    int type(int c) const { return sqlite3_column_type(st_, c); }
    std::int64_t int64(int c) const { return sqlite3_column_int64(st_, c); }
    double real(int c) const { return sqlite3_column_double(st_, c); }
    std::string_view text(int c) const;
    std::string_view name(int c) const { return sqlite3_column_name(st_, c); }

  private:
    sqlite3_stmt* st_ = nullptr;
    sqlite3* db_ = nullptr;
};

}  // namespace sprayd::history
