// Reads a TOML table into plain structs, checking every key against its allowed range.
//
// Every problem found is collected (not only the first), each naming the full key, the value
// given and what is allowed, so a technician can fix a config file in one pass. Keys that the
// reader does not know are reported too: a misspelt key must never be silently ignored.
#pragma once

#include <toml++/toml.h>

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <cstddef>
#include <string_view>
#include <vector>

namespace sprayd::config {

struct Problem {
    std::string key;      // full dotted path, e.g. "plant.motor.resistance_ohm"
    std::string message;  // what is wrong and what is allowed
    int line = 0;         // where the key is in the file; 0 when it is not in it
};

/// Thrown by `throw_if_any` with one line per problem.
class ConfigError : public std::runtime_error {
  public:
    ConfigError(const std::string& what, std::vector<Problem> problems)
        : std::runtime_error(what), problems_(std::move(problems)) {}
    const std::vector<Problem>& problems() const { return problems_; }

  private:
    std::vector<Problem> problems_;
};

/// One table of a TOML document. A reader for an absent table reads nothing and keeps
/// every default, so every section and key is optional.
class TableReader {
  public:
    TableReader(const toml::table* table, std::string path, std::vector<Problem>& problems);

    /// A number (integer or float in the file) in [min, max]. `unit` is shown in messages.
    void number(std::string_view key, double& out, double min, double max,
                std::string_view unit = "");
    void integer(std::string_view key, int& out, int min, int max);
    void boolean(std::string_view key, bool& out);
    void text(std::string_view key, std::string& out);
    /// A string that must be one of `allowed`.
    void choice(std::string_view key, std::string& out,
                std::initializer_list<std::string_view> allowed);

    /// A list of strings, each one of `allowed`, none twice.
    void strings(std::string_view key, std::vector<std::string>& out,
                 const std::vector<std::string_view>& allowed);

    /// The sub-table `key`; reports a problem if `key` exists but is not a table.
    TableReader table(std::string_view key);

    /// Marks `key` as known without reading it (a caller reads it another way).
    void seen(std::string_view key) { seen_.emplace_back(key); }

    /// Reports every key of this table that was never asked for.
    void finish();

    const std::string& path() const { return path_; }
    bool present() const { return table_ != nullptr; }
    /// Adds a problem for a key of this table (for checks that span several keys).
    void problem(std::string_view key, std::string message);

  private:
    const toml::node* get(std::string_view key);
    std::string full(std::string_view key) const;

    const toml::table* table_;
    std::string path_;
    std::vector<Problem>* problems_;
    std::vector<std::string> seen_;
};

/// Throws ConfigError listing every problem, if there are any.
void throw_if_any(const std::vector<Problem>& problems, std::string_view source);

/// Parses a TOML file; a syntax error becomes a ConfigError naming the file, line and column.
toml::table parse_file(const std::string& file);
/// Parses TOML text (for tests and embedded defaults).
toml::table parse_text(std::string_view text, std::string_view source = "<text>");

/// Formats a double compactly for messages ("3", "0.25", "1e-05").
std::string format_number(double v);
/// Levenshtein distance: the edits (insert, delete, change) from a to b, for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace sprayd::config
