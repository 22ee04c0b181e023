// The one logging path: stderr, with syslog priority prefixes that journald understands
// ("<3>..."), plain when stderr is a terminal. Never called from the real-time thread.
//
// A message is always one line: control characters in it (a newline in a job name, an escape
// sequence) are written as \n, \t, \xHH or \u00HH and a backslash as \\, so that no text a
// client sent can split an entry or forge one ("\n<6>...").
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace sprayd::daemon::log {

void info(std::string_view msg);
void notice(std::string_view msg);
void warning(std::string_view msg);
void error(std::string_view msg);

/// `msg` as it is written: one line, control characters escaped.
std::string escape(std::string_view msg);

/// Messages less important than `priority` (syslog's: 3 error, 4 warning, 5 notice, 6 info)
/// are not written. The default writes them all.
void set_max_priority(int priority);
/// "error", "warning", "notice" or "info" as a syslog priority; nullopt for anything else.
std::optional<int> parse_level(std::string_view name);

}  // namespace sprayd::daemon::log
