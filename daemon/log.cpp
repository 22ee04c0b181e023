#include "log.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

namespace sprayd::daemon::log {

namespace {
std::mutex g_mutex;

void emit(int prio, const char* tag, std::string_view msg) {
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr || !isatty(2);
    std::lock_guard<std::mutex> lock(g_mutex);
    if (journal)
        std::fprintf(stderr, "<%d>%.*s\n", prio, static_cast<int>(msg.size()), msg.data());
    else
        std::fprintf(stderr, "sprayd: %s%.*s\n", tag, static_cast<int>(msg.size()), msg.data());
    std::fflush(stderr);
}
}  // namespace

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
