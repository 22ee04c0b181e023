#include "request_fields.hpp"

#include <cmath>
#include <cstdlib>
#include <optional>

#include "config/settings.hpp"
#include "history/schema.hpp"
#include "protocol/protocol.hpp"

namespace sprayd::daemon {

using nlohmann::json;
using protocol::Error;

bool need_number(const json& req, const char* key, double lo, double hi, const char* unit,
                 double& out, json& err, const json& id, const std::string& hint) {
    // A count (a section number) has no unit: it is then left out, not written as "".
    const std::string in_unit = *unit ? std::string(" in ") + unit : std::string();
    const std::string space_unit = *unit ? std::string(" ") + unit : std::string();
    if (!req.contains(key)) {
        err = protocol::error(id, Error::missing_field,
                              std::string("\"") + key + "\" is required (a number" + in_unit + ")");
        return false;
    }
    const json& v = req[key];
    if (!v.is_number()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be a number" + in_unit);
        return false;
    }
    out = v.get<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        err = protocol::error(id, Error::out_of_range,
                              std::string(key) + " = " + config::format_number(out) + space_unit +
                                  " is outside the allowed range " + config::format_number(lo) +
                                  " to " + config::format_number(hi) + space_unit + hint);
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

namespace {
// Times from 1970 to the end of 9999: beyond them a number is a mistake, not a time.
constexpr std::int64_t kLastMs = 253402300799999;

std::optional<std::int64_t> seconds_to_ms(double s) {
    if (!std::isfinite(s) || s < 0.0 || s * 1000.0 > static_cast<double>(kLastMs))
        return std::nullopt;
    return std::llround(s * 1000.0);
}

}  // namespace

bool need_time(const json& req, const char* key, std::int64_t& out, json& err, const json& id) {
    const json& v = req[key];
    std::optional<std::int64_t> t;
    if (v.is_number()) t = seconds_to_ms(v.get<double>());
    if (v.is_string()) {
        // Seconds written as text get the same range as a number, before any conversion.
        const std::string& text = v.get_ref<const std::string&>();
        char* end = nullptr;
        const double s = std::strtod(text.c_str(), &end);
        if (!text.empty() && end == text.c_str() + text.size())
            t = seconds_to_ms(s);
        else
            t = history::parse_time_ms(text);
    }
    if (!t || *t < 0 || *t > kLastMs) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key +
                                  "\" must be an ISO 8601 UTC time (2026-12-13T08:00:00Z) or "
                                  "seconds since 1970, from 1970 to 9999");
        return false;
    }
    out = *t;
    return true;
}

bool optional_flag(const json& req, const char* key, bool& out, json& err, const json& id) {
    out = false;
    if (!req.contains(key)) return true;
    if (!req[key].is_boolean()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be true or false");
        return false;
    }
    out = req[key].get<bool>();
    return true;
}

std::size_t characters(const std::string& utf8) {
    std::size_t n = 0;
    for (const char c : utf8)
        n += (static_cast<unsigned char>(c) & 0xC0u) != 0x80u ? 1 : 0;  // not a continuation byte
    return n;
}

json with_id(json j, const json& id) {
    if (!id.is_null()) j["id"] = id;
    return j;
}

}  // namespace sprayd::daemon
