#include "record_config.hpp"

#include <string>

namespace sprayd::daemon {

namespace {
void read_section_widths(const toml::table& doc, DaemonConfig& c,
                         std::vector<config::Problem>& problems) {
    const toml::node* n = doc.at_path("boom.section_widths_m").node();
    if (n == nullptr) return;
    const std::string key = "boom.section_widths_m";
    const std::string allowed =
        "a list of boom.sections widths in m, each from 0.05 to 50, "
        "left to right, e.g. [3, 3, 4, 4, 3, 3]";
    const auto* a = n->as_array();
    if (a == nullptr) {
        problems.push_back({key, "must be " + allowed});
        return;
    }
    std::vector<double> widths;
    for (const auto& e : *a) {
        const auto v = e.value<double>();
        if (!v || !(*v >= 0.05 && *v <= 50.0)) {
            problems.push_back({key, "holds a value that is not a width; it must be " + allowed});
            return;
        }
        widths.push_back(*v);
    }
    if (static_cast<int>(widths.size()) != c.boom.sections) {
        problems.push_back({key, "has " + std::to_string(widths.size()) + " widths for " +
                                     std::to_string(c.boom.sections) +
                                     " sections (boom.sections); give one per section"});
        return;
    }
    c.boom.section_widths_m = std::move(widths);
}
}  // namespace

void read_record_settings(const toml::table& doc, config::TableReader& root, DaemonConfig& c,
                          std::vector<config::Problem>& problems) {
    read_section_widths(doc, c, problems);
    auto t = root.table("position");
    t.choice("source", c.position_source, {"auto", "gpsd", "none"});
    t.finish();
}

record::BoomGeometry boom_geometry(const DaemonConfig& c) {
    record::BoomGeometry g;
    g.section_widths_m = c.boom.section_widths_m;
    if (g.section_widths_m.empty())
        g.section_widths_m.assign(static_cast<std::size_t>(c.boom.sections),
                                  c.boom.nozzles_per_section * c.boom.nozzle.spacing_m);
    g.antenna_forward_m = c.boom.antenna_forward_m;
    g.antenna_right_m = c.boom.antenna_right_m;
    return g;
}

}  // namespace sprayd::daemon
