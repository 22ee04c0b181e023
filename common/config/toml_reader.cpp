#include "config/toml_reader.hpp"

#include "config/read_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace sprayd::config {

std::string format_number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

namespace {
thread_local std::vector<KeyRead>* t_reads = nullptr;
thread_local ReadRecorder* t_recorder = nullptr;

std::string exact(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}
std::string exact(const std::string& s) {
    return "\"" + s + "\"";
}
// What the file gives where something else was expected, in its own words.
std::string found(const toml::node& n) {
    if (auto s = n.value_exact<std::string>()) return "is \"" + *s + "\" (text)";
    if (auto b = n.value_exact<bool>()) return *b ? "is true" : "is false";
    if (auto i = n.value_exact<int64_t>()) return "is " + std::to_string(*i);
    if (auto d = n.value_exact<double>()) return "is " + format_number(*d);
    if (n.is_array()) return "is a list";
    if (n.is_table()) return "is a table";
    return "is a date or time";
}

std::string exact(const std::vector<std::string>& v) {
    std::string out = "[";
    for (const auto& s : v)
        out += (out.size() > 1 ? ", " : "") + exact(s);
    return out + "]";
}
}  // namespace

ReadRecorder::ReadRecorder() : outer_(t_recorder) {
    t_recorder = this;
    t_reads = &reads_;
}
ReadRecorder::~ReadRecorder() {
    t_recorder = outer_;
    t_reads = outer_ != nullptr ? &outer_->reads_ : nullptr;
}

TableReader::TableReader(const toml::table* table, std::string path, std::vector<Problem>& problems)
    : table_(table), path_(std::move(path)), problems_(&problems) {}

std::string TableReader::full(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void TableReader::problem(std::string_view key, std::string message) {
    int line = 0;
    if (table_ != nullptr)
        if (const toml::node* n = table_->get(key)) line = static_cast<int>(n->source().begin.line);
    problems_->push_back({full(key), std::move(message), line});
}

const toml::node* TableReader::get(std::string_view key) {
    seen_.emplace_back(key);
    if (table_ == nullptr) return nullptr;
    return table_->get(key);
}

void TableReader::number(std::string_view key, double& out, double min, double max,
                         std::string_view unit) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    std::string range = "between " + format_number(min) + " and " + format_number(max);
    if (!unit.empty()) range += " " + std::string(unit);
    double v = 0.0;
    if (auto i = n->value_exact<int64_t>()) {
        v = static_cast<double>(*i);
    } else if (auto d = n->value_exact<double>()) {
        v = *d;
    } else {
        problem(key, found(*n) + "; must be a number " + range);
        return;
    }
    if (!std::isfinite(v) || v < min || v > max) {
        problem(key, "is " + format_number(v) + "; must be " + range);
        return;
    }
    if (t_reads) t_reads->push_back({full(key), exact(out), exact(v)});
    out = v;
}

void TableReader::integer(std::string_view key, int& out, int min, int max) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    std::string range = "a whole number from " + std::to_string(min) + " to " + std::to_string(max);
    auto i = n->value_exact<int64_t>();
    if (!i) {
        problem(key, found(*n) + "; must be " + range);
        return;
    }
    if (*i < min || *i > max) {
        problem(key, "is " + std::to_string(*i) + "; must be " + range);
        return;
    }
    if (t_reads)
        t_reads->push_back({full(key), exact(static_cast<double>(out)), exact(static_cast<double>(*i))});
    out = static_cast<int>(*i);
}

void TableReader::boolean(std::string_view key, bool& out) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    auto b = n->value_exact<bool>();
    if (!b) {
        problem(key, found(*n) + "; must be true or false");
        return;
    }
    if (t_reads) t_reads->push_back({full(key), out ? "true" : "false", *b ? "true" : "false"});
    out = *b;
}

void TableReader::text(std::string_view key, std::string& out) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    auto s = n->value_exact<std::string>();
    if (!s) {
        problem(key, found(*n) + "; must be text in quotes");
        return;
    }
    if (t_reads) t_reads->push_back({full(key), exact(out), exact(*s)});
    out = *s;
}

void TableReader::choice(std::string_view key, std::string& out,
                         std::initializer_list<std::string_view> allowed) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    std::string list;
    for (auto a : allowed)
        list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
    auto s = n->value_exact<std::string>();
    if (!s) {
        problem(key, found(*n) + "; must be one of " + list);
        return;
    }
    if (std::find(allowed.begin(), allowed.end(), *s) == allowed.end()) {
        problem(key, "is \"" + *s + "\"; must be one of " + list);
        return;
    }
    if (t_reads) t_reads->push_back({full(key), exact(out), exact(*s)});
    out = *s;
}

void TableReader::strings(std::string_view key, std::vector<std::string>& out,
                          const std::vector<std::string_view>& allowed) {
    const toml::node* n = get(key);
    if (n == nullptr) return;
    std::string list;
    for (auto a : allowed)
        list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
    if (!n->is_array()) {
        problem(key, found(*n) + "; must be a list of " + list);
        return;
    }
    std::vector<std::string> v;
    for (const auto& e : *n->as_array()) {
        auto str = e.value_exact<std::string>();
        if (!str || std::find(allowed.begin(), allowed.end(), *str) == allowed.end()) {
            problem(key, "holds " + (str ? "\"" + *str + "\"" : std::string("a non-string")) +
                             "; each entry must be one of " + list);
            return;
        }
        if (std::find(v.begin(), v.end(), *str) != v.end()) {
            problem(key, "names \"" + *str + "\" twice");
            return;
        }
        v.push_back(*str);
    }
    if (t_reads) t_reads->push_back({full(key), exact(out), exact(v)});
    out = std::move(v);
}

TableReader TableReader::table(std::string_view key) {
    const toml::node* n = get(key);
    if (n == nullptr) return TableReader(nullptr, full(key), *problems_);
    if (!n->is_table()) {
        problem(key, found(*n) + "; must be a table ([" + full(key) + "])");
        return TableReader(nullptr, full(key), *problems_);
    }
    return TableReader(n->as_table(), full(key), *problems_);
}

void TableReader::finish() {
    if (table_ == nullptr) return;
    std::string known;
    for (const auto& s : seen_)
        known += (known.empty() ? "" : ", ") + s;
    for (const auto& [k, v] : *table_) {
        (void)v;
        if (std::find(seen_.begin(), seen_.end(), k.str()) == seen_.end()) {
            std::string near;
            std::size_t near_edits = 3;  // a typo: two edits at most
            for (const auto& s : seen_)
                if (const std::size_t e = edit_distance(k.str(), s); e < near_edits) {
                    near = s;
                    near_edits = e;
                }
            const std::string hint = near.empty() ? "" : "; did you mean " + near + "?";
            problem(k.str(), "is not a known key here" + hint + " (known: " + known + ")");
        }
    }
}

void throw_if_any(const std::vector<Problem>& problems, std::string_view source) {
    if (problems.empty()) return;
    std::ostringstream os;
    os << source << ": " << problems.size() << (problems.size() == 1 ? " problem" : " problems");
    for (const auto& p : problems) {
        os << "\n  ";
        if (p.line > 0) os << source << ":" << p.line << ": ";
        os << p.key << " " << p.message;
    }
    throw ConfigError(os.str(), problems);
}

namespace {
ConfigError parse_error(const toml::parse_error& e, std::string_view source) {
    std::ostringstream os;
    const auto& b = e.source().begin;
    os << source << ":" << b.line << ":" << b.column << ": TOML syntax error: " << e.description();
    return ConfigError(os.str(), {{std::string(source), std::string(e.description())}});
}
}  // namespace

toml::table parse_file(const std::string& file) {
    try {
        return toml::parse_file(file);
    } catch (const toml::parse_error& e) {
        throw parse_error(e, file);
    }
}

toml::table parse_text(std::string_view text, std::string_view source) {
    try {
        return toml::parse(text, source);
    } catch (const toml::parse_error& e) {
        throw parse_error(e, source);
    }
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = up;
        }
    }
    return row[b.size()];
}

}  // namespace sprayd::config
