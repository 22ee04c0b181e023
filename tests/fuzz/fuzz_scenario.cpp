// The scenario loader (common/sim/scenario, docs/SCENARIOS.md): any text. A scenario is
// either refused with a config::ConfigError naming the problems, or it loads and answers the
// real-time loop's questions (speed, faults, local time) with finite numbers at any time.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "config/toml_reader.hpp"
#include "sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace sprayd;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    static const model::PlantParams base{};
    sim::Scenario sc;
    try {
        sc = sim::parse_scenario(text, base, "<fuzz>");
    } catch (const config::ConfigError& e) {
        if (e.problems().empty() && std::string_view(e.what()).empty()) std::abort();
        return 0;
    }
    for (double t : {0.0, 0.5, 1.0, 59.9, 3600.0, 1e6, 1e7, 1e9}) {
        const double lt = sc.local_time(t);
        const double v = sc.speed_kmh(t);
        if (!std::isfinite(lt) || !std::isfinite(v) || v < 0.0 || v > 60.0) std::abort();
        for (auto k :
             {sim::FaultKind::pressure_open, sim::FaultKind::rt_stall, sim::FaultKind::speed_lost})
            (void)sc.fault_active(k, t);
    }
    return 0;
}
