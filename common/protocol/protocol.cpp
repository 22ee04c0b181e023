#include "protocol/protocol.hpp"

namespace sprayd::protocol {

std::string_view error_code(Error e) {
    switch (e) {
        case Error::bad_json:
            return "bad_json";
        case Error::unknown_command:
            return "unknown_command";
        case Error::missing_field:
            return "missing_field";
        case Error::bad_value:
            return "bad_value";
        case Error::out_of_range:
            return "out_of_range";
        case Error::not_authorized:
            return "not_authorized";
        case Error::unstable_gains:
            return "unstable_gains";
        case Error::wrong_mode:
            return "wrong_mode";
        case Error::line_too_long:
            return "line_too_long";
        case Error::busy:
            return "busy";
        case Error::no_history:
            return "no_history";
        case Error::timeout:
            return "timeout";
    }
    return "unknown";
}

nlohmann::json error(const nlohmann::json& id, Error e, std::string_view message) {
    nlohmann::json j = {{"class", "error"}, {"code", error_code(e)}, {"message", message}};
    if (!id.is_null()) j["id"] = id;
    return j;
}

std::string to_line(const nlohmann::json& j) {
    std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    s.push_back('\n');
    return s;
}

}  // namespace sprayd::protocol
