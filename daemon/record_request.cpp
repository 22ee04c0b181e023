#include "record_request.hpp"

#include <cmath>

#include "protocol/protocol.hpp"
#include "record_config.hpp"
#include "request_fields.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using protocol::Error;

namespace {
constexpr std::size_t kMaxText = 100, kMaxNote = 1000, kMaxProducts = 16;

// A text field of 1 to `max` characters, if given.
std::optional<json> text(const json& req, const char* key, std::size_t max,
                         std::optional<std::string>& out, const json& id) {
    if (!req.contains(key)) return std::nullopt;
    const json& v = req[key];
    if (!v.is_string() || v.get<std::string>().empty() || characters(v.get<std::string>()) > max)
        return protocol::error(id, Error::bad_value,
                               std::string("\"") + key + "\" must be a text of 1 to " +
                                   std::to_string(max) + " characters");
    out = v.get<std::string>();
    return std::nullopt;
}

std::optional<json> products(const json& req, history::JobRecord& rec, const json& id) {
    if (!req.contains("products")) return std::nullopt;
    const json& list = req["products"];
    const auto bad = [&](const std::string& why) {
        return protocol::error(id, Error::bad_value,
                               "\"products\" " + why +
                                   "; give a list of {\"name\": text, \"dose\": number > 0, "
                                   "\"unit\": text such as \"l/ha\"} (at most 16)");
    };
    if (!list.is_array() || list.size() > kMaxProducts) return bad("is not a list of products");
    for (const auto& p : list) {
        if (!p.is_object() || !p.contains("name") || !p["name"].is_string() ||
            p["name"].get<std::string>().empty() ||
            characters(p["name"].get<std::string>()) > kMaxText)
            return bad("holds a product without a name of 1 to 100 characters");
        if (!p.contains("dose") || !p["dose"].is_number() || !(p["dose"].get<double>() > 0.0) ||
            !std::isfinite(p["dose"].get<double>()))
            return bad("holds a product without a dose above 0");
        history::Product out{p["name"].get<std::string>(), p["dose"].get<double>(), "l/ha"};
        if (p.contains("unit")) {
            if (!p["unit"].is_string() || p["unit"].get<std::string>().empty() ||
                characters(p["unit"].get<std::string>()) > 20)
                return bad("holds a unit that is not a text of 1 to 20 characters");
            out.unit = p["unit"].get<std::string>();
        }
        rec.products.push_back(std::move(out));
    }
    return std::nullopt;
}

std::string boom_text(const DaemonConfig& cfg) {
    const record::BoomGeometry g = boom_geometry(cfg);
    return json{{"section_widths_m", g.section_widths_m},
                {"antenna_forward_m", g.antenna_forward_m},
                {"antenna_right_m", g.antenna_right_m}}
        .dump();
}
}  // namespace

std::optional<json> read_job_record(const json& req, const std::string& user,
                                    const DaemonConfig& cfg, history::JobRecord& rec,
                                    const json& id) {
    if (auto e = text(req, "field", kMaxText, rec.field, id)) return e;
    if (auto e = text(req, "crop", kMaxText, rec.crop, id)) return e;
    if (auto e = text(req, "operator", kMaxText, rec.operator_name, id)) return e;
    if (!rec.operator_name) rec.operator_name = user;
    if (auto e = text(req, "note", kMaxNote, rec.note, id)) return e;
    if (req.contains("water_lha")) {
        const json& w = req["water_lha"];
        if (!w.is_number() || !(w.get<double>() > 0.0 && w.get<double>() <= 5000.0))
            return protocol::error(id, Error::bad_value,
                                   "\"water_lha\" must be a number of L/ha above 0, at most 5000");
        rec.water_lha = w.get<double>();
    }
    if (auto e = products(req, rec, id)) return e;
    rec.boom = boom_text(cfg);
    return std::nullopt;
}

}  // namespace sprayd::daemon
