// The one logging path. Under systemd (stderr is the journal's stream: $JOURNAL_STREAM names
// the file stderr is) each message is a native journal entry with PRIORITY=, MESSAGE= and the
// fields its caller gives (SPRAYD_EVENT=, SPRAYD_ALARM=, SPRAYD_MODE=, ...), or a line with a
// syslog priority prefix ("<4>...") when the journal takes no entry; anywhere else (a terminal,
// a file, a pipe) a plain line "sprayd: warning: ...". Never called from the real-time thread.
//
// A message is always one line: control characters in it (a newline in a job name, an escape
// sequence) are written as \n, \t, \xHH or \u00HH and a backslash as \\, so that no text a
// client sent can split an entry or forge one ("\n<6>...").
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sprayd::daemon::log {

/// A structured journal field: `name` in journald's alphabet (A-Z, 0-9, _, not leading _).
struct Field {
    std::string name, value;
};
using Fields = std::vector<Field>;

void info(std::string_view msg, const Fields& fields = {});
void notice(std::string_view msg, const Fields& fields = {});
void warning(std::string_view msg, const Fields& fields = {});
void error(std::string_view msg, const Fields& fields = {});

/// `msg` as it is written: one line, control characters escaped.
std::string escape(std::string_view msg);

/// Messages less important than `priority` (syslog's: 3 error, 4 warning, 5 notice, 6 info)
/// are not written. The default writes them all.
void set_max_priority(int priority);
/// "error", "warning", "notice" or "info" as a syslog priority; nullopt for anything else.
std::optional<int> parse_level(std::string_view name);

/// sd_journal's documented test: stderr is the journal when $JOURNAL_STREAM ("device:inode",
/// decimal) names the device and inode that fstat(2) gives. Null or malformed: not the journal.
bool journal_stream_is(const char* journal_stream, dev_t device, ino_t inode);
/// Whether this process's stderr is the journal now.
bool on_journal();

/// The fields of the native journal entry for a message, "NAME=value" each: PRIORITY,
/// SYSLOG_IDENTIFIER=sprayd, MESSAGE (escaped, as on stderr), then `fields` in their order;
/// a field whose name journald would refuse is left out.
std::vector<std::string> journal_entry(int priority, std::string_view msg, const Fields& fields);

}  // namespace sprayd::daemon::log
