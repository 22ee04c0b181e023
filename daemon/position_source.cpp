#include "position_source.hpp"

#include "position_gpsd.hpp"
#include "position_sim.hpp"
#include "units/round.hpp"

namespace sprayd::daemon {

std::unique_ptr<PositionSource> make_position_source(const DaemonConfig& cfg) {
    if (cfg.position_source == "none") return nullptr;
    if (cfg.position_source == "auto" && cfg.backend == "sim") {
        // The simulated sprayer is where its scenario's track puts it, or nowhere.
        if (cfg.scenario.empty()) return nullptr;
        sim::Scenario sc = sim::load_scenario(cfg.scenario, cfg.model.plant, cfg.boom.sections);
        if (!sc.track) return nullptr;
        return std::make_unique<SimPositionSource>(std::move(sc));
    }
    return std::make_unique<GpsdPositionSource>(cfg.speed_gpsd);
}

nlohmann::json fix_json(const PositionFix& f) {
    using units::round_to;
    if (!f.has_fix()) return {{"fix", "none"}};
    nlohmann::json j = {{"fix", f.mode >= 3 ? "3d" : "2d"},
                        {"lat_deg", round_to(f.lat_deg, 1e-8)},
                        {"lon_deg", round_to(f.lon_deg, 1e-8)}};
    if (f.alt_m) j["alt_m"] = round_to(*f.alt_m, 0.01);
    if (f.track_deg) j["track_deg"] = round_to(*f.track_deg, 0.1);
    if (f.speed_kmh) j["speed_kmh"] = round_to(*f.speed_kmh, 0.01);
    if (f.hdop) j["hdop"] = round_to(*f.hdop, 0.01);
    if (f.satellites) j["satellites"] = *f.satellites;
    return j;
}

}  // namespace sprayd::daemon
