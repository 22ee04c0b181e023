#include "record_model.hpp"

#include "units.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {
std::optional<double> opt_number(const json& j, const char* key) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return std::nullopt;
    return it->get<double>();
}
std::string text(const json& j, const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}
int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return 0;
}
}  // namespace

bool JobMapView::at(int col, int row) const {
    if (col < 0 || row < 0 || row >= rows || col >= cols) return false;
    const std::string& r = cells[static_cast<std::size_t>(row)];
    const auto digit = static_cast<std::size_t>(col / 4);
    if (digit >= r.size()) return false;
    return ((hex_value(r[digit]) >> (3 - col % 4)) & 1) != 0;
}

void apply_record_status(RecordView& view, const json& status) {
    if (const auto it = status.find("job"); it != status.end() && it->is_object()) {
        const json& j = *it;
        JobDetail d;
        d.name = text(j, "name");
        d.started = text(j, "started");
        d.field = text(j, "field");
        d.crop = text(j, "crop");
        d.operator_name = text(j, "operator");
        d.area_from = text(j, "area_from");
        d.area_ha = opt_number(j, "area_ha").value_or(0.0);
        d.volume_l = opt_number(j, "volume_l").value_or(0.0);
        d.overlap_ha = opt_number(j, "overlap_ha");
        d.gaps_ha = opt_number(j, "gaps_ha");
        d.water_lha = opt_number(j, "water_lha");
        if (const auto p = j.find("products"); p != j.end() && p->is_array())
            for (const auto& x : *p)
                if (x.is_object())
                    d.products.push_back(
                        format("%s %g %s", text(x, "name").c_str(),
                               opt_number(x, "dose").value_or(0.0), text(x, "unit").c_str()));
        view.job = std::move(d);
    } else {
        view.job.reset();
    }
    view.position = PositionView{};
    if (const auto it = status.find("position"); it != status.end() && it->is_object()) {
        PositionView& p = view.position;
        p.known = true;
        p.fix = text(*it, "fix");
        p.lat_deg = opt_number(*it, "lat_deg").value_or(0.0);
        p.lon_deg = opt_number(*it, "lon_deg").value_or(0.0);
        p.hdop = opt_number(*it, "hdop");
        if (const auto s = opt_number(*it, "satellites")) p.satellites = static_cast<int>(*s);
    }
}

void apply_job_map(RecordView& view, const json& reply) {
    JobMapView m;
    m.received = true;
    m.cols = static_cast<int>(opt_number(reply, "cols").value_or(0.0));
    m.rows = static_cast<int>(opt_number(reply, "rows").value_or(0.0));
    m.cell_m = opt_number(reply, "cell_m").value_or(1.0);
    m.west_m = opt_number(reply, "west_m").value_or(0.0);
    m.south_m = opt_number(reply, "south_m").value_or(0.0);
    if (const auto it = reply.find("cells"); it != reply.end() && it->is_array())
        for (const auto& r : *it)
            m.cells.push_back(r.is_string() ? r.get<std::string>() : std::string());
    if (static_cast<int>(m.cells.size()) != m.rows || m.cell_m <= 0.0) m.cols = m.rows = 0;
    if (const auto p = reply.find("position"); p != reply.end() && p->is_object()) {
        m.has_position = true;
        m.x_m = opt_number(*p, "x_m").value_or(0.0);
        m.y_m = opt_number(*p, "y_m").value_or(0.0);
        m.heading_deg = opt_number(*p, "heading_deg").value_or(0.0);
    }
    const auto j = reply.find("job");
    m.job_running = j != reply.end() && j->is_object();
    view.map = std::move(m);
}

}  // namespace sprayd::spraytop
