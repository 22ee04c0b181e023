#include "record/job_wire.hpp"

#include <stdexcept>

namespace sprayd::record {

using nlohmann::json;

namespace {
template <class T>
json or_null(const std::optional<T>& v) {
    return v ? json(*v) : json(nullptr);
}
template <class T>
std::optional<T> opt(const json& j, const char* key) {
    const auto it = j.find(key);
    if (it == j.end() || it->is_null()) return std::nullopt;
    return it->get<T>();
}
template <class T>
std::optional<T> opt_at(const json& a, std::size_t i) {
    if (a.at(i).is_null()) return std::nullopt;
    return a[i].get<T>();
}
}  // namespace

json record_to_wire(const JobData& job) {
    json products = json::array();
    for (const auto& p : job.record.products)
        products.push_back({{"name", p.name}, {"dose", p.dose}, {"unit", p.unit}});
    return {{"id", job.id},
            {"name", job.record.name},
            {"started_ms", job.started_ms},
            {"stopped_ms", or_null(job.stopped_ms)},
            {"area_ha", job.area_ha},
            {"volume_l", job.volume_l},
            {"overlap_ha", or_null(job.overlap_ha)},
            {"gaps_ha", or_null(job.gaps_ha)},
            {"field", or_null(job.record.field)},
            {"crop", or_null(job.record.crop)},
            {"operator", or_null(job.record.operator_name)},
            {"water_lha", or_null(job.record.water_lha)},
            {"note", or_null(job.record.note)},
            {"boom", or_null(job.record.boom)},
            {"products", std::move(products)}};
}

JobData record_from_wire(const json& j) {
    try {
        JobData job;
        job.id = j.at("id").get<std::int64_t>();
        job.record.name = j.at("name").get<std::string>();
        job.started_ms = j.at("started_ms").get<std::int64_t>();
        job.stopped_ms = opt<std::int64_t>(j, "stopped_ms");
        job.area_ha = j.at("area_ha").get<double>();
        job.volume_l = j.at("volume_l").get<double>();
        job.overlap_ha = opt<double>(j, "overlap_ha");
        job.gaps_ha = opt<double>(j, "gaps_ha");
        job.record.field = opt<std::string>(j, "field");
        job.record.crop = opt<std::string>(j, "crop");
        job.record.operator_name = opt<std::string>(j, "operator");
        job.record.water_lha = opt<double>(j, "water_lha");
        job.record.note = opt<std::string>(j, "note");
        job.record.boom = opt<std::string>(j, "boom");
        job.boom = boom_from_record(job.record.boom);
        for (const auto& p : j.at("products"))
            job.record.products.push_back({p.at("name").get<std::string>(),
                                           p.at("dose").get<double>(),
                                           p.at("unit").get<std::string>()});
        return job;
    } catch (const json::exception& e) {
        throw std::runtime_error(std::string("sprayd sent a job record that cannot be read: ") +
                                 e.what());
    }
}

json position_to_wire(const history::PositionRow& p) {
    return json::array({p.t_ms, p.fix, or_null(p.lat_deg), or_null(p.lon_deg), or_null(p.alt_m),
                        or_null(p.track_deg), or_null(p.speed_kmh), or_null(p.hdop),
                        or_null(p.satellites), p.sections, p.target_rate_lha,
                        p.actual_rate_lha});
}

history::PositionRow position_from_wire(const json& a) {
    if (!a.is_array() || a.size() != 12)
        throw std::runtime_error("sprayd sent a position that is not an array of 12 values");
    history::PositionRow p;
    p.t_ms = a[0].get<std::int64_t>();
    p.fix = a[1].get<int>();
    p.lat_deg = opt_at<double>(a, 2);
    p.lon_deg = opt_at<double>(a, 3);
    p.alt_m = opt_at<double>(a, 4);
    p.track_deg = opt_at<double>(a, 5);
    p.speed_kmh = opt_at<double>(a, 6);
    p.hdop = opt_at<double>(a, 7);
    p.satellites = opt_at<int>(a, 8);
    p.sections = a[9].get<std::uint32_t>();
    p.target_rate_lha = a[10].get<double>();
    p.actual_rate_lha = a[11].get<double>();
    return p;
}

json event_to_wire(const JobEvent& e) {
    return {{"id", e.id},          {"t_ms", e.t_ms},
            {"kind", e.kind},      {"actor", e.actor},
            {"old", or_null(e.old_value)}, {"new", or_null(e.new_value)},
            {"note", or_null(e.note)}};
}

JobEvent event_from_wire(const json& j) {
    return {j.at("id").get<std::int64_t>(), j.at("t_ms").get<std::int64_t>(),
            j.at("kind").get<std::string>(), j.at("actor").get<std::string>(),
            opt<std::string>(j, "old"),      opt<std::string>(j, "new"),
            opt<std::string>(j, "note")};
}

json alarm_to_wire(const JobAlarm& a) {
    return {{"id", a.id},
            {"code", a.code},
            {"raised_ms", a.raised_ms},
            {"cleared_ms", or_null(a.cleared_ms)},
            {"cleared_by", or_null(a.cleared_by)},
            {"message", a.message}};
}

JobAlarm alarm_from_wire(const json& j) {
    JobAlarm a;
    a.id = j.at("id").get<std::int64_t>();
    a.code = j.at("code").get<std::string>();
    a.raised_ms = j.at("raised_ms").get<std::int64_t>();
    a.cleared_ms = opt<std::int64_t>(j, "cleared_ms");
    a.cleared_by = opt<std::string>(j, "cleared_by");
    a.message = j.at("message").get<std::string>();
    return a;
}

}  // namespace sprayd::record
