// The one logging path: stderr, with syslog priority prefixes that journald understands
// ("<3>..."), plain when stderr is a terminal. Never called from the real-time thread.
#pragma once

#include <string_view>

namespace sprayd::daemon::log {

void info(std::string_view msg);
void notice(std::string_view msg);
void warning(std::string_view msg);
void error(std::string_view msg);

}  // namespace sprayd::daemon::log
