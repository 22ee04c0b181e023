// What the job export tests share (test_shapefile, test_report): a temporary directory and
// running a command with a time bound, its output read back.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace sprayd::testing {

struct ExportTempDir {
    std::filesystem::path path;
    ExportTempDir() {
        char tmpl[] = "/tmp/sprayd-export-XXXXXX";
        path = ::mkdtemp(tmpl);
    }
    ~ExportTempDir() { std::filesystem::remove_all(path); }
    ExportTempDir(const ExportTempDir&) = delete;
    ExportTempDir& operator=(const ExportTempDir&) = delete;
};

struct CommandResult {
    int exit_code = -1;  // -1: did not exit normally
    std::string output;  // stdout and stderr
};

/// Runs `cmd` under `timeout` (killed after `limit_s`), its stderr with its stdout.
inline CommandResult run_command(const std::string& cmd, int limit_s = 60) {
    CommandResult r;
    const std::string full =
        "timeout -k 5 " + std::to_string(limit_s) + " " + cmd + " 2>&1";
    FILE* p = ::popen(full.c_str(), "r");
    if (p == nullptr) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0)
        r.output.append(buf, n);
    const int status = ::pclose(p);
    if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    return r;
}

}  // namespace sprayd::testing
