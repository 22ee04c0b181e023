// Who is on the other end of the socket, and may they change things (chrony's model: one
// function decides, from the peer's credentials).
#pragma once

#include <sys/types.h>

#include <string>

namespace sprayd::daemon {

struct Peer {
    pid_t pid = -1;
    uid_t uid = static_cast<uid_t>(-1);
    gid_t gid = static_cast<gid_t>(-1);
    std::string user;     // the user name, or the uid as a number
    bool writer = false;  // root or a member of the control group
};

/// The control group's gid; -1 if no such group exists (then only root may write).
gid_t lookup_group(const std::string& name);

/// Reads SO_PEERCRED of a connected Unix socket and decides `writer`.
Peer identify_peer(int fd, gid_t control_gid);

}  // namespace sprayd::daemon
