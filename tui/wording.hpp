// The daemon's words for a person at a command line: its refusals name the JSON fields of the
// protocol ("bar", "force"); sprayctl's user typed words and flags (`set pressure`, `--force`).
// And the command nearest to a mistyped one.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sprayd::tui {

/// The daemon's refusal `message` of `request`, with the number's field named as a person says
/// it: "bar = 9 bar is outside ..." -> "pressure 9 bar is outside ..." (both clients).
std::string plain_words(const nlohmann::json& request, std::string message);

/// The same, and the fields named as sprayctl's user typed
/// them: "bar = 9 bar is outside ..." -> "pressure 9 bar is outside ...", `send "force":true`
/// -> "add --force", `"switch":true` -> "--switch".
std::string command_line_words(const nlohmann::json& request, std::string message);

/// A refusal as sprayctl shows it: the message in command-line words on stderr ("sprayctl CMD:
/// code: message"), and with --json the daemon's error object on stdout. Returns 1.
int report_refusal(const nlohmann::json& request, const nlohmann::json& reply, bool print_json,
                   const char* cmd);

/// An `ack` event as a person reads it: its `new` (the JSON list of the alarms it cleared) and
/// `note` ("still active: [...]") as "cleared pressure_low; still active: overpressure", or
/// "nothing to clear" (both clients).
std::string ack_event_text(const std::string& cleared, const std::string& note);

/// The word of `known` nearest to `typed` (at most 2 edits, or a prefix of one); "" if none is.
std::string nearest(const std::string& typed, const std::vector<std::string>& known);

}  // namespace sprayd::tui
