// One connection to gpsd through libgps, shared by the speed source and the position source:
// a thread of its own that connects, asks for JSON reports, hands each report that carries a
// fix mode (a TPV) to its owner, and reconnects every second while gpsd is away (and after
// 5 s on a connection that says nothing, not even gpsd's VERSION). The owner's callbacks run on
// that thread.
#pragma once

#include <gps.h>

#include <atomic>
#include <functional>
#include <string>
#include <thread>

namespace sprayd::daemon {

struct GpsdConfig {
    std::string host = "localhost";
    std::string port = "2947";
};

class GpsdClient {
  public:
    /// A report with its fix mode; libgps keeps the satellites and DOPs of the SKY reports
    /// between them in the same gps_data_t.
    using OnReport = std::function<void(const gps_data_t&)>;
    /// Connected (true) or lost (false).
    using OnLink = std::function<void(bool)>;

    /// `who` begins the log lines: "speed source gpsd", "position".
    GpsdClient(GpsdConfig cfg, std::string who, OnReport on_report, OnLink on_link = {});
    ~GpsdClient();
    GpsdClient(const GpsdClient&) = delete;
    GpsdClient& operator=(const GpsdClient&) = delete;

    void start();
    /// Prompt: the thread wakes at least every 100 ms.
    void stop();
    /// "localhost:2947"
    std::string where() const { return cfg_.host + ":" + cfg_.port; }

  private:
    void run();
    void session(gps_data_t& gps);

    GpsdConfig cfg_;
    std::string who_;
    OnReport on_report_;
    OnLink on_link_;
    std::thread thread_;
    std::atomic<bool> running_{false};
};

}  // namespace sprayd::daemon
