#include "record_status.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "local_time.hpp"

namespace sprayd::tui {

using nlohmann::json;

void print_record_status(const json& st) {
    if (st.contains("position")) {
        const json& p = st["position"];
        const std::string fix = p.value("fix", "none");
        if (fix == "none") {
            std::printf("position    no fix\n");
        } else {
            const double lat = p.value("lat_deg", 0.0), lon = p.value("lon_deg", 0.0);
            std::printf("position    %.7f deg %s, %.7f deg %s  %s fix", std::fabs(lat),
                        lat < 0 ? "S" : "N", std::fabs(lon), lon < 0 ? "W" : "E", fix.c_str());
            if (p.contains("hdop")) std::printf(", HDOP %.1f", p["hdop"].get<double>());
            if (p.contains("satellites"))
                std::printf(", %d satellites", p["satellites"].get<int>());
            if (p.contains("track_deg"))
                std::printf(", track %.0f deg", p["track_deg"].get<double>());
            std::printf("\n");
        }
    }
    if (st.contains("job")) {
        const json& j = st["job"];
        std::printf("job         \"%s\" since %s: %.4f ha", j.value("name", "").c_str(),
                    local_time_text(j.value("started", "")).c_str(), j.value("area_ha", 0.0));
        if (j.contains("overlap_ha"))
            std::printf(" (overlap %.4f ha)", j["overlap_ha"].get<double>());
        std::printf(", %.2f L (%s)\n", j.value("volume_l", 0.0), j.value("area_from", "").c_str());
    }
}

}  // namespace sprayd::tui
