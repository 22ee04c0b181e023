// The directories of the paths given to sprayd (--socket, --db, the configuration): only the
// last one is made, and that is said. A typo higher up ("/rnu/sprayd/sprayd.sock") is refused
// with the part that does not exist named, instead of a tree of directories made as root.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>

namespace sprayd::daemon {

/// Makes the directory that holds `file` when it is missing and its own parent exists; returns
/// the directory made (nullopt when there was nothing to make). Throws std::runtime_error
/// naming what does not exist, or why mkdir failed. `what` names the path for the message
/// ("the control socket").
std::optional<std::string> make_last_directory(const std::string& file, mode_t mode,
                                               const std::string& what);

}  // namespace sprayd::daemon
