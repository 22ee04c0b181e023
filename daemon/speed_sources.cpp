#include "speed_sources.hpp"

#include <algorithm>
#include <exception>
#include <limits>

#include "can_speed_source.hpp"
#include "gpsd_speed_source.hpp"
#include "log.hpp"
#include "replay_speed_source.hpp"

namespace sprayd::daemon {

namespace {

using Factory = std::unique_ptr<SpeedSource> (*)(const DaemonConfig&, const SpeedOptions&);

std::unique_ptr<SpeedSource> make_can(const DaemonConfig& c, const SpeedOptions&) {
    try {
        return std::make_unique<CanSpeedSource>(open_socketcan_speed(c.speed_can), c.speed_can);
    } catch (const std::exception& e) {
        log::warning(std::string("speed source can unavailable: ") + e.what());
        return nullptr;
    }
}
std::unique_ptr<SpeedSource> make_gpsd(const DaemonConfig& c, const SpeedOptions&) {
    return std::make_unique<GpsdSpeedSource>(c.speed_gpsd);
}
std::unique_ptr<SpeedSource> make_replay(const DaemonConfig& c, const SpeedOptions& o) {
    if (o.replay_file.empty()) return nullptr;
    return std::make_unique<ReplaySpeedSource>(o.replay_file, c.speed_can, o.replay_scale);
}

// Indexed by speed::Source. sim and fixed have no class: the plant reading and the typed
// speed feed them.
constexpr std::array<Factory, speed::kSourceCount> kFactories = {
    make_can,     // can
    make_gpsd,    // gpsd
    make_replay,  // replay
    nullptr,      // sim
    nullptr,      // fixed
};

}  // namespace

std::optional<double> parse_replay_rate(const std::string& text) {
    if (text == "max") return 0.0;
    try {
        std::size_t used = 0;
        const double v = std::stod(text, &used);
        if (used == text.size() && v >= 0.1 && v <= 1000.0) return v;
    } catch (const std::exception&) {
    }
    return std::nullopt;
}

void put_replay_first(DaemonConfig& cfg, const SpeedOptions& o) {
    if (o.replay_file.empty()) return;
    auto& order = cfg.speed.order;
    std::erase_if(order,
                  [](const speed::SourceSetting& s) { return s.source == speed::Source::replay; });
    // Compressed time shows the log's accelerations scale^2 times larger; with "max" the log's
    // timing is gone altogether, so the bound does not apply to it.
    const double s = o.replay_scale;
    const double accel_scale = s > 0.0 ? s * s : std::numeric_limits<double>::infinity();
    order.insert(order.begin(), {speed::Source::replay, s > 0.0 ? 0.3 : 1.0, accel_scale});
}

SpeedSources make_speed_sources(const DaemonConfig& cfg, const SpeedOptions& o) {
    SpeedSources out;
    for (const auto& setting : cfg.speed.order) {
        const auto i = static_cast<std::size_t>(setting.source);
        if (out[i] || kFactories[i] == nullptr) continue;
        out[i] = kFactories[i](cfg, o);
        if (out[i]) log::info("speed: " + out[i]->describe());
    }
    return out;
}

}  // namespace sprayd::daemon
