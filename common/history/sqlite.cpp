#include "history/sqlite.hpp"

namespace sprayd::history {

namespace {
[[noreturn]] void fail(sqlite3* db, int rc, const std::string& what) {
    const char* msg = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    throw DbError(db != nullptr ? sqlite3_extended_errcode(db) : rc, what + ": " + msg);
}
}  // namespace

Db::Db(const std::string& path, int flags) {
    const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
        const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
        const int code = db_ != nullptr ? sqlite3_extended_errcode(db_) : rc;
        sqlite3_close(db_);
        db_ = nullptr;
        throw DbError(code, "cannot open " + path + ": " + msg);
    }
    sqlite3_extended_result_codes(db_, 1);
}

Db::~Db() {
    close();
}

Db& Db::operator=(Db&& o) noexcept {
    if (this != &o) {
        close();
        db_ = o.db_;
        o.db_ = nullptr;
    }
    return *this;
}

void Db::close() {
    if (db_ != nullptr) sqlite3_close_v2(db_);
    db_ = nullptr;
}

void Db::exec(std::string_view sql) {
    char* err = nullptr;
    const std::string s(sql);
    const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
    if (rc != SQLITE_OK) {
        const std::string msg = err != nullptr ? err : sqlite3_errstr(rc);
        sqlite3_free(err);
        throw DbError(sqlite3_extended_errcode(db_), s.substr(0, 60) + ": " + msg);
    }
}

std::string Db::scalar_text(std::string_view sql) {
    Stmt st(*this, sql);
    return st.step() ? std::string(st.text(0)) : std::string();
}

std::int64_t Db::scalar_int(std::string_view sql) {
    Stmt st(*this, sql);
    return st.step() ? st.int64(0) : 0;
}

Stmt::Stmt(const Db& db, std::string_view sql) : db_(db.get()) {
    const int rc = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                      SQLITE_PREPARE_PERSISTENT, &st_, nullptr);
    if (rc != SQLITE_OK) fail(db_, rc, "cannot prepare \"" + std::string(sql.substr(0, 60)) + "\"");
}

Stmt::~Stmt() {
    sqlite3_finalize(st_);
}

Stmt& Stmt::operator=(Stmt&& o) noexcept {
    if (this != &o) {
        sqlite3_finalize(st_);
        st_ = o.st_;
        db_ = o.db_;
        o.st_ = nullptr;
    }
    return *this;
}

Stmt& Stmt::bind(int i, std::int64_t v) {
    sqlite3_bind_int64(st_, i, v);
    return *this;
}
Stmt& Stmt::bind(int i, double v) {
    sqlite3_bind_double(st_, i, v);
    return *this;
}
Stmt& Stmt::bind(int i, std::string_view v) {
    sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
}
Stmt& Stmt::bind_null(int i) {
    sqlite3_bind_null(st_, i);
    return *this;
}
Stmt& Stmt::bind_or_null(int i, const std::optional<std::string>& v) {
    return v ? bind(i, std::string_view(*v)) : bind_null(i);
}

bool Stmt::step() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    const std::string sql = sqlite3_sql(st_) != nullptr ? sqlite3_sql(st_) : "";
    // The message first: the reset below would replace it.
    const int code = sqlite3_extended_errcode(db_);
    const std::string msg = sqlite3_errmsg(db_);
    reset();
    throw DbError(code, "\"" + sql.substr(0, 60) + "\": " + msg);
}

int Stmt::run() {
    while (step()) {
    }
    const int changed = sqlite3_changes(db_);
    reset();
    return changed;
}

void Stmt::reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
}

std::string_view Stmt::text(int c) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, c));
    return p != nullptr
               ? std::string_view(p, static_cast<std::size_t>(sqlite3_column_bytes(st_, c)))
               : std::string_view();
}

}  // namespace sprayd::history
