#include "gpsd_client.hpp"

#include <chrono>

#include "log.hpp"

namespace sprayd::daemon {

namespace {
constexpr std::chrono::seconds kSilentGpsd{5};
}  // namespace

GpsdClient::GpsdClient(GpsdConfig cfg, std::string who, OnReport on_report, OnLink on_link)
    : cfg_(std::move(cfg)),
      who_(std::move(who)),
      on_report_(std::move(on_report)),
      on_link_(std::move(on_link)) {}

GpsdClient::~GpsdClient() {
    stop();
}

void GpsdClient::start() {
    if (running_.exchange(true)) return;
    thread_ = std::thread([this] { run(); });
}

void GpsdClient::stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
}

void GpsdClient::run() {
    bool told_down = false;
    while (running_) {
        gps_data_t gps{};
        if (gps_open(cfg_.host.c_str(), cfg_.port.c_str(), &gps) != 0) {
            if (!told_down)
                log::warning(who_ + ": cannot connect to gpsd at " + where() +
                             "; retrying every second");
            told_down = true;
            for (int i = 0; i < 10 && running_; ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            continue;
        }
        told_down = false;
        session(gps);
        gps_close(&gps);
    }
}

// One connection, until gpsd goes away or stop() is called.
void GpsdClient::session(gps_data_t& gps) {
    const bool asked = gps_stream(&gps, WATCH_ENABLE | WATCH_JSON, nullptr) == 0;
    if (on_link_) on_link_(true);
    log::info(who_ + ": connected to gpsd at " + where());
    bool lost = false;
    // gpsd answers a connection with its VERSION and a WATCH with the devices: a connection
    // that says nothing at all (a listener that is not gpsd yet, or no longer) is left and tried
    // again rather than waited on for ever.
    bool heard = false;
    const auto since = std::chrono::steady_clock::now();
    while (running_) {
        if (!asked || (!heard && std::chrono::steady_clock::now() - since > kSilentGpsd)) {
            log::warning(who_ + ": gpsd at " + where() + " said nothing in " +
                         std::to_string(kSilentGpsd.count()) + " s; reconnecting");
            lost = true;
            break;
        }
        // Wake at least every 100 ms so that stop() is prompt.
        if (!gps_waiting(&gps, 100000)) continue;
        const int got = gps_read(&gps, nullptr, 0);
        if (got < 0) {
            log::warning(who_ + ": lost gpsd at " + where() + "; reconnecting");
            lost = true;
            break;
        }
        if (got > 0) heard = true;
        // Only a report that carries the fix mode (a TPV) says anything about the fix.
        if ((gps.set & MODE_SET) == 0) continue;
        on_report_(gps);
    }
    // Say goodbye only to a gpsd that is still there: writing to a closed socket would raise
    // SIGPIPE (sprayd ignores it, a program embedding this client may not).
    if (!lost && !running_) gps_stream(&gps, WATCH_DISABLE, nullptr);
    if (on_link_) on_link_(false);
}

}  // namespace sprayd::daemon
