#include "sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "config/toml_reader.hpp"

namespace sprayd::sim {

namespace {
constexpr FaultKind kAllFaults[] = {FaultKind::pressure_open,   FaultKind::pressure_short,
                                    FaultKind::pressure_stuck,  FaultKind::pressure_lost,
                                    FaultKind::nozzles_blocked, FaultKind::rt_stall,
                                    FaultKind::speed_lost,      FaultKind::gps_lost};

const toml::array* array_of(const toml::table& doc, std::string_view key,
                            std::vector<config::Problem>& problems) {
    const toml::node* n = doc.get(key);
    if (n == nullptr) return nullptr;
    if (!n->is_array_of_tables()) {
        problems.push_back(
            {std::string(key), "must be an array of tables ([[" + std::string(key) + "]])"});
        return nullptr;
    }
    return n->as_array();
}
}  // namespace

std::string_view fault_name(FaultKind k) {
    switch (k) {
        case FaultKind::pressure_open:
            return "pressure_open";
        case FaultKind::pressure_short:
            return "pressure_short";
        case FaultKind::pressure_stuck:
            return "pressure_stuck";
        case FaultKind::pressure_lost:
            return "pressure_lost";
        case FaultKind::nozzles_blocked:
            return "nozzles_blocked";
        case FaultKind::rt_stall:
            return "rt_stall";
        case FaultKind::speed_lost:
            return "speed_lost";
        case FaultKind::gps_lost:
            return "gps_lost";
    }
    return "?";
}

double Scenario::local_time(double t_s) const {
    if (loop && duration_s > 0.0) return std::fmod(t_s, duration_s);
    return t_s;
}

double Scenario::speed_kmh(double t_s) const {
    if (speed.empty()) return 0.0;
    const double t = local_time(t_s);
    if (t <= speed.front().t_s) return speed.front().kmh;
    if (t >= speed.back().t_s) return speed.back().kmh;
    // Few points: a linear scan is cheap and allocation-free.
    for (std::size_t i = 1; i < speed.size(); ++i) {
        if (t <= speed[i].t_s) {
            const auto& a = speed[i - 1];
            const auto& b = speed[i];
            const double w = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1.0;
            return a.kmh + w * (b.kmh - a.kmh);
        }
    }
    return speed.back().kmh;
}

bool Scenario::fault_active(FaultKind kind, double t_s) const {
    const double t = local_time(t_s);
    for (const auto& f : faults)
        if (f.kind == kind && t >= f.t_s && t < f.t_s + f.duration_s) return true;
    return false;
}

namespace {
void read_speed_points(const toml::table& doc, Scenario& sc,
                       std::vector<config::Problem>& problems) {
    if (const auto* a = array_of(doc, "speed", problems)) {
        for (std::size_t i = 0; i < a->size(); ++i) {
            config::TableReader t((*a)[i].as_table(), "speed[" + std::to_string(i) + "]", problems);
            SpeedPoint p{0.0, 0.0};
            t.number("t_s", p.t_s, 0.0, 1e7, "s");
            t.number("kmh", p.kmh, 0.0, 60.0, "km/h");
            t.finish();
            if (!sc.speed.empty() && p.t_s < sc.speed.back().t_s)
                t.problem("t_s", "is " + config::format_number(p.t_s) +
                                     "; speed points must be in time order");
            sc.speed.push_back(p);
        }
    }
}

void read_section_switches(const toml::table& doc, Scenario& sc,
                           std::vector<config::Problem>& problems, int boom_sections) {
    if (const auto* a = array_of(doc, "sections", problems)) {
        for (std::size_t i = 0; i < a->size(); ++i) {
            const auto* tbl = (*a)[i].as_table();
            const std::string path = "sections[" + std::to_string(i) + "]";
            config::TableReader t(tbl, path, problems);
            SectionSwitch s{0.0, 0};
            t.number("t_s", s.t_s, 0.0, 1e7, "s");
            t.seen("on");
            t.finish();
            const toml::node* on = tbl->get("on");
            if (on == nullptr || !on->is_array()) {
                problems.push_back(
                    {path + ".on", "must be a list of the open sections, e.g. [1, 2, 3]"});
            } else {
                for (const auto& e : *on->as_array()) {
                    auto v = e.value_exact<int64_t>();
                    if (!v || *v < 1 || *v > 32)
                        problems.push_back({path + ".on", "holds section numbers from 1 to 32"});
                    else if (*v > boom_sections)
                        problems.push_back(
                            {path + ".on", "holds section " + std::to_string(*v) +
                                               "; the boom has " + std::to_string(boom_sections) +
                                               " sections (boom.sections), numbered from 1"});
                    else
                        s.mask |= 1u << (*v - 1);
                }
            }
            sc.sections.push_back(s);
        }
    }
}

void read_faults(const toml::table& doc, Scenario& sc, std::vector<config::Problem>& problems) {
    if (const auto* a = array_of(doc, "fault", problems)) {
        for (std::size_t i = 0; i < a->size(); ++i) {
            config::TableReader t((*a)[i].as_table(), "fault[" + std::to_string(i) + "]", problems);
            Fault f{0.0, 1.0, FaultKind::pressure_open};
            t.number("t_s", f.t_s, 0.0, 1e7, "s");
            t.number("duration_s", f.duration_s, 0.0, 1e7, "s");
            std::string kind = "pressure_open";
            t.choice("kind", kind,
                     {"pressure_open", "pressure_short", "pressure_stuck", "pressure_lost",
                      "nozzles_blocked", "rt_stall", "speed_lost", "gps_lost"});
            for (FaultKind k : kAllFaults)
                if (fault_name(k) == kind) f.kind = k;
            t.finish();
            sc.faults.push_back(f);
        }
    }
}

void read_track(config::TableReader& root, Scenario& sc) {
    auto t = root.table("track");
    if (!t.present()) return;
    record::FieldTrack tr;
    t.number("start_lat_deg", tr.start.lat_deg, -89.0, 89.0, "deg");
    t.number("start_lon_deg", tr.start.lon_deg, -180.0, 180.0, "deg");
    t.number("heading_deg", tr.heading_deg, 0.0, 360.0, "deg");
    t.number("row_length_m", tr.row_length_m, 1.0, 10000.0, "m");
    t.integer("rows", tr.rows, 1, 1000);
    t.number("row_spacing_m", tr.row_spacing_m, 0.5, 100.0, "m");
    std::string turn = "right";
    t.choice("first_turn", turn, {"right", "left"});
    tr.first_turn_right = turn == "right";
    t.finish();
    sc.track = tr;
}

}  // namespace

Scenario parse_scenario(std::string_view text, const model::PlantParams& base,
                        std::string_view source, int boom_sections) {
    const toml::table doc = config::parse_text(text, source);
    std::vector<config::Problem> problems;
    Scenario sc;
    sc.plant = base;
    config::TableReader root(&doc, "", problems);
    root.text("name", sc.name);
    root.number("duration_s", sc.duration_s, 0.0, 1e7, "s");
    root.boolean("loop", sc.loop);

    auto plant = root.table("plant");
    model::read_plant_params(plant, sc.plant);

    auto perturb = root.table("perturb");
    double km = 1.0, dz = 1.0;
    perturb.number("km_scale", km, 0.1, 10.0);
    perturb.number("deadzone_scale", dz, 0.0, 10.0);
    perturb.finish();
    if (km != 1.0 || dz != 1.0) sc.plant = model::perturbed(sc.plant, km, dz);

    read_track(root, sc);

    root.seen("speed");  // arrays of tables, read below
    root.seen("sections");
    root.seen("fault");
    root.finish();

    read_speed_points(doc, sc, problems);
    read_section_switches(doc, sc, problems, boom_sections);
    read_faults(doc, sc, problems);
    config::throw_if_any(problems, source);
    return sc;
}

Scenario load_scenario(const std::string& file, const model::PlantParams& base, int boom_sections) {
    std::ifstream in(file);
    if (!in)
        throw config::ConfigError(file + ": cannot read the scenario file",
                                  {{file, "cannot read"}});
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_scenario(ss.str(), base, file, boom_sections);
}

}  // namespace sprayd::sim
