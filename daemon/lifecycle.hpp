// How sprayd ends. Every signal whose default action would end the process, and an exception
// that escapes a handler on the io thread, go through the one safe stop (the valve holds, the
// sections close, the socket goes, the history is committed), so that nothing leaves the
// sprayer as it was. SIGHUP is the reload request: it never ends sprayd.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "asio.hpp"

namespace sprayd::daemon {

/// The asynchronous signals sprayd handles: every one whose default action ends the process
/// (SIGPIPE and SIGXFSZ are ignored instead; faults such as SIGSEGV cannot be handled safely).
std::vector<int> handled_signals();
/// "SIGTERM", "SIGRTMIN+3", ...
std::string signal_name(int sig);

/// Exit status when an exception stopped the io thread (EX_SOFTWARE): non-zero, so that
/// systemd's Restart=on-failure starts sprayd again.
inline constexpr int kExitInternalError = 70;

class Lifecycle {
  public:
    /// Takes the signals at once: from here on, none of them ends the process by itself.
    explicit Lifecycle(boost::asio::io_context& ioc);
    Lifecycle(const Lifecycle&) = delete;
    Lifecycle& operator=(const Lifecycle&) = delete;

    /// Runs the io thread until a stop; calls `safe_stop` once (on the io thread for a
    /// signal, after run() for an exception) and returns the exit status: 0 for SIGTERM and
    /// SIGINT, 128 + the signal for any other, kExitInternalError for an exception.
    int run(const std::function<void()>& safe_stop);
    /// What SIGHUP does (on the io thread): the reload request. Without one, SIGHUP is logged
    /// and changes nothing; it never ends sprayd.
    void on_reload(std::function<void()> reload) { reload_ = std::move(reload); }

  private:
    void wait();

    boost::asio::io_context& ioc_;
    boost::asio::signal_set signals_;
    std::function<void()> safe_stop_;
    std::function<void()> reload_;
    int status_ = 0;
};

}  // namespace sprayd::daemon
