// spraytop in a tmux server of its own, as a test drives it: keys in with send-keys, the screen
// out with capture-pane -p. The including test defines SPRAYD_BIN_DIR.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"

namespace sprayd::test {

using namespace std::chrono_literals;

// spraytop in a tmux server of its own, at `width` x `height`, in the zone `tz`.
class Tmux {
  public:
    Tmux(const std::string& socket, int width, int height, const std::string& tz = "UTC")
        : dir_(make_temp_dir()) {
        const std::string command = "env LANG=C.UTF-8 LC_ALL=C.UTF-8 TZ=" + tz +
                                    " " SPRAYD_BIN_DIR "/spraytop --socket " + socket + " 2>" +
                                    dir_ + "/top.err";
        if (run({"new-session", "-d", "-s", "top", "-x", std::to_string(width), "-y",
                 std::to_string(height), command}) != 0)
            throw std::runtime_error("tmux new-session failed");
    }
    ~Tmux() {
        run({"kill-server"});
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    Tmux(const Tmux&) = delete;
    Tmux& operator=(const Tmux&) = delete;
    int run(std::vector<std::string> args) {
        args.insert(args.begin(), {"tmux", "-S", dir_ + "/tmux.sock", "-f", "/dev/null"});
        return run_command(args, &out_, nullptr, dir_);
    }
    std::string capture() {
        run({"capture-pane", "-p", "-t", "top"});
        return out_;
    }
    void key(const std::string& k) {
        run({"send-keys", "-t", "top", k});
        std::this_thread::sleep_for(50ms);
    }
    ::testing::AssertionResult shows(const std::vector<std::string>& texts,
                                     std::chrono::seconds timeout = 10s) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        std::string screen;
        for (;;) {
            screen = capture();
            bool all = true;
            for (const auto& t : texts)
                all = all && screen.find(t) != std::string::npos;
            if (all) return ::testing::AssertionSuccess();
            if (std::chrono::steady_clock::now() > deadline) break;
            std::this_thread::sleep_for(200ms);
        }
        std::string wanted;
        for (const auto& t : texts)
            wanted += " \"" + t + "\"";
        return ::testing::AssertionFailure() << "the screen never showed" << wanted << ":\n"
                                             << screen;
    }

  private:
    std::string dir_, out_;
};

inline bool have_tmux() {
    return run_command({"tmux", "-V"}) == 0;
}

}  // namespace sprayd::test
