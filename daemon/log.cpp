#include "log.hpp"

#include <sys/stat.h>
#include <sys/uio.h>
#include <systemd/sd-journal.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

namespace sprayd::daemon::log {

namespace {
std::mutex g_mutex;
std::atomic<int> g_max_priority{7};

bool valid_field_name(std::string_view n) {
    if (n.empty() || n.size() > 64 || n[0] == '_' || (n[0] >= '0' && n[0] <= '9')) return false;
    for (const char c : n)
        if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
    return true;
}

// sd_journal_sendv() reports success when no journald listens (it drops the entry): the
// socket's presence is asked first, and without it the stream gets the line.
bool send_to_journal(int prio, std::string_view msg, const Fields& fields) {
    if (::access("/run/systemd/journal/socket", W_OK) != 0) return false;
    const std::vector<std::string> entry = journal_entry(prio, msg, fields);
    std::vector<iovec> iov;
    iov.reserve(entry.size());
    for (const auto& f : entry)
        iov.push_back({const_cast<char*>(f.data()), f.size()});
    return sd_journal_sendv(iov.data(), static_cast<int>(iov.size())) >= 0;
}

void emit(int prio, const char* tag, std::string_view msg, const Fields& fields) {
    if (prio > g_max_priority.load(std::memory_order_relaxed)) return;
    const bool journal = on_journal();
    std::lock_guard<std::mutex> lock(g_mutex);
    if (journal && send_to_journal(prio, msg, fields)) return;
    const std::string line = escape(msg);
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

bool journal_stream_is(const char* journal_stream, dev_t device, ino_t inode) {
    if (journal_stream == nullptr) return false;
    const char* end = journal_stream + std::strlen(journal_stream);
    unsigned long long dev = 0, ino = 0;
    const auto d = std::from_chars(journal_stream, end, dev);
    if (d.ec != std::errc() || d.ptr == end || *d.ptr != ':') return false;
    const auto i = std::from_chars(d.ptr + 1, end, ino);
    if (i.ec != std::errc() || i.ptr != end || i.ptr == d.ptr + 1) return false;
    return dev == static_cast<unsigned long long>(device) &&
           ino == static_cast<unsigned long long>(inode);
}

bool on_journal() {
    const char* js = std::getenv("JOURNAL_STREAM");
    struct stat st {};
    if (js == nullptr || ::fstat(2, &st) != 0) return false;
    return journal_stream_is(js, st.st_dev, st.st_ino);
}

std::vector<std::string> journal_entry(int priority, std::string_view msg, const Fields& fields) {
    std::vector<std::string> out;
    out.reserve(3 + fields.size());
    out.push_back("PRIORITY=" + std::to_string(priority));
    out.push_back("SYSLOG_IDENTIFIER=sprayd");
    out.push_back("MESSAGE=" + escape(msg));
    for (const auto& f : fields)
        if (valid_field_name(f.name)) out.push_back(f.name + "=" + f.value);
    return out;
}

void info(std::string_view msg, const Fields& fields) {
    emit(6, "", msg, fields);
}
void notice(std::string_view msg, const Fields& fields) {
    emit(5, "", msg, fields);
}
void warning(std::string_view msg, const Fields& fields) {
    emit(4, "warning: ", msg, fields);
}
void error(std::string_view msg, const Fields& fields) {
    emit(3, "error: ", msg, fields);
}

}  // namespace sprayd::daemon::log
