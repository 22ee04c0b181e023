#include "request_fields.hpp"

#include <cmath>
#include <optional>

#include "config/settings.hpp"
#include "history/schema.hpp"
#include "protocol/protocol.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using protocol::Error;

bool need_number(const json& req, const char* key, double lo, double hi, const char* unit,
                 double& out, json& err, const json& id, const std::string& hint) {
    if (!req.contains(key)) {
        err =
            protocol::error(id, Error::missing_field,
                            std::string("\"") + key + "\" is required (a number in " + unit + ")");
        return false;
    }
    const json& v = req[key];
    if (!v.is_number()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be a number in " + unit);
        return false;
    }
    out = v.get<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        err = protocol::error(id, Error::out_of_range,
                              std::string(key) + " = " + config::format_number(out) + " " + unit +
                                  " is outside the allowed range " + config::format_number(lo) +
                                  " to " + config::format_number(hi) + " " + unit + hint);
        return false;
    }
    return true;
}

bool need_string(const json& req, const char* key, std::string& out, json& err, const json& id,
                 const std::string& allowed) {
    if (!req.contains(key)) {
        err = protocol::error(id, Error::missing_field,
                              std::string("\"") + key + "\" is required: one of " + allowed);
        return false;
    }
    if (!req[key].is_string()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be one of " + allowed);
        return false;
    }
    out = req[key].get<std::string>();
    return true;
}

bool need_time(const json& req, const char* key, std::int64_t& out, json& err, const json& id) {
    const json& v = req[key];
    std::optional<std::int64_t> t;
    if (v.is_number()) t = history::parse_time_ms(std::to_string(v.get<double>()));
    if (v.is_string()) t = history::parse_time_ms(v.get<std::string>());
    if (!t) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key +
                                  "\" must be an ISO 8601 UTC time (2026-12-13T08:00:00Z) or "
                                  "seconds since 1970");
        return false;
    }
    out = *t;
    return true;
}

json with_id(json j, const json& id) {
    if (!id.is_null()) j["id"] = id;
    return j;
}

}  // namespace sprayd::daemon
