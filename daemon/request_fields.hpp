// Reading a request's fields: each returns false after filling `err` with the reply to send,
// which says what was wrong and what is allowed.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace sprayd::daemon {

/// A number in [lo, hi]; `hint` is appended to the out-of-range message.
bool need_number(const nlohmann::json& req, const char* key, double lo, double hi,
                 const char* unit, double& out, nlohmann::json& err, const nlohmann::json& id,
                 const std::string& hint = "");
/// A string; `allowed` lists the words the message names.
bool need_string(const nlohmann::json& req, const char* key, std::string& out,
                 nlohmann::json& err, const nlohmann::json& id, const std::string& allowed);
/// A time: ISO 8601 UTC text or seconds since 1970, within 1970 to 9999.
bool need_time(const nlohmann::json& req, const char* key, std::int64_t& out,
               nlohmann::json& err, const nlohmann::json& id);

/// An optional true/false field (false when absent).
bool optional_flag(const nlohmann::json& req, const char* key, bool& out, nlohmann::json& err,
                   const nlohmann::json& id);
/// The characters (code points) of valid UTF-8 text, as limits in the documentation count.
std::size_t characters(const std::string& utf8);

/// `j` with the request's id, when it had one.
nlohmann::json with_id(nlohmann::json j, const nlohmann::json& id);

}  // namespace sprayd::daemon
