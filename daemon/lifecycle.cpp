#include "lifecycle.hpp"

#include <csignal>
#include <cstring>
#include <exception>

#include "log.hpp"

namespace sprayd::daemon {

std::vector<int> handled_signals() {
    std::vector<int> s = {SIGHUP,  SIGINT,    SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2,
                          SIGALRM, SIGVTALRM, SIGPROF, SIGIO,   SIGPWR,  SIGSTKFLT};
    for (int r = SIGRTMIN; r <= SIGRTMAX; ++r)
        s.push_back(r);
    return s;
}

std::string signal_name(int sig) {
    if (sig >= SIGRTMIN && sig <= SIGRTMAX)
        return sig == SIGRTMIN ? "SIGRTMIN" : "SIGRTMIN+" + std::to_string(sig - SIGRTMIN);
    if (const char* abbrev = sigabbrev_np(sig)) return std::string("SIG") + abbrev;
    return "signal " + std::to_string(sig);
}

Lifecycle::Lifecycle(boost::asio::io_context& ioc) : ioc_(ioc), signals_(ioc) {
    for (int s : handled_signals()) {
        boost::system::error_code ec;
        signals_.add(s, ec);
        if (ec) log::warning("cannot handle " + signal_name(s) + ": " + ec.message());
    }
}

void Lifecycle::wait() {
    signals_.async_wait([this](boost::system::error_code ec, int sig) {
        if (ec) return;
        if (sig == SIGHUP) {
            // The reload request: never a stop, whatever the reload makes of the file.
            if (reload_) {
                log::notice("SIGHUP: reloading the configuration");
                reload_();
            } else {
                log::notice("SIGHUP: reload requested; nothing to reload, nothing changed");
            }
            wait();
            return;
        }
        // SIGTERM and SIGINT are requests to stop; any other signal is unexpected, and the
        // exit status says so, so that systemd starts sprayd again.
        status_ = sig == SIGTERM || sig == SIGINT ? 0 : 128 + sig;
        log::info("stopping on " + signal_name(sig) +
                  (status_ == 0 ? std::string()
                                : " (unexpected: exit status " + std::to_string(status_) + ")"));
        signals_.cancel();
        safe_stop_();
        ioc_.stop();
    });
}

int Lifecycle::run(const std::function<void()>& safe_stop) {
    safe_stop_ = safe_stop;
    wait();
    try {
        ioc_.run();
    } catch (const std::exception& e) {
        log::error(std::string("internal error on the io thread: ") + e.what() +
                   "; stopping safely");
        status_ = kExitInternalError;
        safe_stop_();
    } catch (...) {
        log::error("internal error on the io thread (an unknown exception); stopping safely");
        status_ = kExitInternalError;
        safe_stop_();
    }
    return status_;
}

}  // namespace sprayd::daemon
