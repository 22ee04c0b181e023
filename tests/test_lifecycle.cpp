// How sprayd ends: every signal that would end the process, and an exception escaping a
// handler on the io thread, go through the one safe stop; SIGHUP never stops it.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <memory>
#include <stdexcept>

#include "asio.hpp"
#include "lifecycle.hpp"

using namespace sprayd::daemon;
namespace asio = boost::asio;

namespace {
struct Outcome {
    int status = -1;
    int stops = 0;
    bool timed_out = false;
};
// Runs a Lifecycle with `setup` posted on its io thread; a 5 s timer ends a run that hangs.
template <class F>
Outcome run(F setup) {
    asio::io_context ioc;
    Lifecycle life(ioc);
    Outcome r;
    asio::steady_timer guard(ioc, std::chrono::seconds(5));
    guard.async_wait([&](boost::system::error_code ec) {
        if (ec) return;
        r.timed_out = true;
        ioc.stop();
    });
    asio::post(ioc, [&] { setup(ioc); });
    r.status = life.run([&] {
        ++r.stops;
        guard.cancel();
    });
    return r;
}
}  // namespace

TEST(Lifecycle, EveryFatalSignalIsHandled) {
    const auto s = handled_signals();
    for (int sig : {SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF,
                    SIGIO, SIGPWR, SIGSTKFLT, SIGRTMIN, SIGRTMAX})
        EXPECT_NE(std::find(s.begin(), s.end(), sig), s.end()) << signal_name(sig);
    EXPECT_EQ(signal_name(SIGUSR1), "SIGUSR1");
    EXPECT_EQ(signal_name(SIGRTMIN + 2), "SIGRTMIN+2");
}

TEST(Lifecycle, TermAndIntStopCleanly) {
    for (int sig : {SIGTERM, SIGINT}) {
        const Outcome r = run([sig](asio::io_context&) { ::raise(sig); });
        EXPECT_FALSE(r.timed_out);
        EXPECT_EQ(r.status, 0) << signal_name(sig);
        EXPECT_EQ(r.stops, 1);
    }
}

TEST(Lifecycle, AnyOtherSignalStopsSafelyWithAFailureStatus) {
    for (int sig : {SIGUSR1, SIGUSR2, SIGALRM, SIGQUIT, SIGRTMIN}) {
        const Outcome r = run([sig](asio::io_context&) { ::raise(sig); });
        EXPECT_FALSE(r.timed_out);
        EXPECT_EQ(r.status, 128 + sig) << signal_name(sig);
        EXPECT_EQ(r.stops, 1);
    }
}

TEST(Lifecycle, HangupNeverStops) {
    Outcome r = run([](asio::io_context& ioc) {
        ::raise(SIGHUP);
        // Still running 200 ms later: then a SIGTERM ends it.
        auto t = std::make_shared<asio::steady_timer>(ioc, std::chrono::milliseconds(200));
        t->async_wait([t](boost::system::error_code) {
            ::raise(SIGHUP);
            ::raise(SIGTERM);
        });
    });
    EXPECT_FALSE(r.timed_out);
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(r.stops, 1);
}

TEST(Lifecycle, AnExceptionOnTheIoThreadStopsSafely) {
    const Outcome r = run([](asio::io_context& ioc) {
        asio::post(ioc, [] { throw std::runtime_error("a handler failed"); });
    });
    EXPECT_FALSE(r.timed_out);
    EXPECT_EQ(r.status, kExitInternalError);
    EXPECT_EQ(r.stops, 1);
}
