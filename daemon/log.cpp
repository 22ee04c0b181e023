#include "log.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

namespace sprayd::daemon::log {

namespace {
std::mutex g_mutex;
std::atomic<int> g_max_priority{7};

void emit(int prio, const char* tag, std::string_view msg) {
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr || !isatty(2);
    const std::string line = escape(msg);
    if (prio > g_max_priority.load(std::memory_order_relaxed)) return;
    std::lock_guard<std::mutex> lock(g_mutex);
    if (journal)
        std::fprintf(stderr, "<%d>%s\n", prio, line.c_str());
    else
        std::fprintf(stderr, "sprayd: %s%s\n", tag, line.c_str());
    std::fflush(stderr);
}
}  // namespace

std::string escape(std::string_view msg) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(msg.size());
    for (std::size_t i = 0; i < msg.size(); ++i) {
        const auto c = static_cast<unsigned char>(msg[i]);
        // C1 controls arrive in UTF-8 as 0xC2 0x80..0x9F; a terminal acts on them too.
        if (c == 0xC2 && i + 1 < msg.size() && static_cast<unsigned char>(msg[i + 1]) >= 0x80 &&
            static_cast<unsigned char>(msg[i + 1]) <= 0x9F) {
            const auto c1 = static_cast<unsigned char>(msg[++i]);
            out += "\\u00";
            out += kHex[c1 >> 4];
            out += kHex[c1 & 0xF];
        } else if (c == '\\') {
            out += "\\\\";
        } else if (c == '\n') {
            out += "\\n";
        } else if (c == '\r') {
            out += "\\r";
        } else if (c == '\t') {
            out += "\\t";
        } else if (c < 0x20 || c == 0x7F) {
            out += "\\x";
            out += kHex[c >> 4];
            out += kHex[c & 0xF];
        } else {
            out += static_cast<char>(c);
        }
    }
    return out;
}

void set_max_priority(int priority) {
    g_max_priority.store(priority, std::memory_order_relaxed);
}

std::optional<int> parse_level(std::string_view name) {
    if (name == "error") return 3;
    if (name == "warning") return 4;
    if (name == "notice") return 5;
    if (name == "info") return 6;
    return std::nullopt;
}

void info(std::string_view msg) {
    emit(6, "", msg);
}
void notice(std::string_view msg) {
    emit(5, "", msg);
}
void warning(std::string_view msg) {
    emit(4, "warning: ", msg);
}
void error(std::string_view msg) {
    emit(3, "error: ", msg);
}

}  // namespace sprayd::daemon::log
