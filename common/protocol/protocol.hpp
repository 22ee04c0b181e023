// The control socket's protocol: JSON objects, one per line, each with a `class`
// (docs/PROTOCOL.md). Shared by the daemon and its clients.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace sprayd::protocol {

inline constexpr int kProtoMajor = 1;
inline constexpr int kProtoMinor = 2;  // 1: history, export, job; event messages. 2: calibrate,
                                       // ack, job_export, job_map
inline constexpr std::size_t kMaxLineBytes = 4096;
inline constexpr int kMaxClients = 64;
inline constexpr int kWriterRoom = 8;    // of kMaxClients, kept for root and the control group
inline constexpr int kMaxPerUser = 32;   // connections of one uid other than root
inline constexpr int kMaxWatchHz = 100;
inline constexpr const char* kDefaultSocket = "/run/sprayd/sprayd.sock";

/// Stable error codes: clients may switch on them.
enum class Error {
    bad_json,         // the line is not a JSON object
    unknown_command,  // no such `class`
    missing_field,    // a required field is absent
    bad_value,        // a field has the wrong type or is not one of the allowed words
    out_of_range,     // a number outside its allowed range (the message gives it)
    not_authorized,   // a write from a read-only peer
    unstable_gains,   // gains outside the configured stability bound (message: bound, theorem)
    wrong_mode,       // the command needs another mode (e.g. jog outside manual)
    line_too_long,    // more than kMaxLineBytes before a newline
    busy,             // the daemon cannot take it now (command queue full, too many clients)
    no_history,       // history or export asked for, but the history database is not available
    timeout,          // a request line left unfinished too long; the connection is closed
};
std::string_view error_code(Error e);

/// {"class":"error","id":..,"code":..,"message":..}; `id` is left out when null.
nlohmann::json error(const nlohmann::json& id, Error e, std::string_view message);

/// One line on the wire.
std::string to_line(const nlohmann::json& j);

}  // namespace sprayd::protocol
