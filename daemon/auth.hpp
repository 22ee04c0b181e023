// Who is on the other end of the socket, and may they change things (chrony's model: one
// function decides, from the peer's credentials). The socket's directory is 0755 and the
// socket 0666, so every local user reaches sprayd; writes are decided here: root, or a peer
// whose own groups hold the control group.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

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

/// The groups of the process at the other end of `fd`: SO_PEERGROUPS (what the peer holds
/// now, Linux 4.13 on), else the group database's list for `uid` (getgrouplist).
std::vector<gid_t> peer_groups(int fd, uid_t uid, gid_t gid);

/// Reads SO_PEERCRED of a connected Unix socket and decides `writer`: uid 0, or the control
/// group as the peer's gid or among its groups.
Peer identify_peer(int fd, gid_t control_gid);

}  // namespace sprayd::daemon
