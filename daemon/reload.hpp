// The reload request (SIGHUP, systemd's ExecReload=): the configuration file is read again and
// checked as at start-up. What can change while the loop runs is applied; every other key that
// changed is named as needing a restart; an invalid file changes nothing and says why.
//
// Applied live (read only on the io thread, each time it is used):
//   daemon.slow_client_timeout_s, regulation.nudge_pct, gains.h_max_s, gains.delta_max_v
#pragma once

#include <string>
#include <vector>

#include "daemon_config.hpp"

namespace sprayd::daemon {

struct ReloadResult {
    bool valid = false;                // the file was read and passed every check
    std::string problem;               // why not
    std::vector<std::string> applied;  // "gains.h_max_s = 0.3 (was 0.23)"
    std::vector<std::string> restart;  // keys that changed and wait for a restart
};

class ConfigReloader {
  public:
    /// `file` as sprayd started with it (empty: the built-in defaults, nothing to reload);
    /// `running` is the configuration the daemon uses, edited in place by reload().
    ConfigReloader(std::string file, DaemonConfig& running);

    /// Reads the file again; on the io thread.
    ReloadResult reload();

    /// The result as log lines: what was applied, what needs a restart, or why nothing was.
    static std::vector<std::string> describe(const ReloadResult& r, const std::string& file);

  private:
    std::string file_;
    DaemonConfig& running_;
    std::string text_;  // the file as last applied
};

}  // namespace sprayd::daemon
