// Who a new connection is, found off the io thread. SO_PEERCRED is immediate, but the user's
// name (getpwuid_r) and, without SO_PEERGROUPS, its groups (getgrouplist) go through NSS,
// which may ask LDAP or sssd over the network and wait seconds. The io thread feeds the
// watchdog and the watchers, so those lookups run on the daemon's background thread (the one
// that reads the history for clients, whose every step is bounded), one connection after the
// other, and the connection is admitted (or refused) on the io thread when its peer is known.
#pragma once

#include <sys/types.h>

#include <functional>

#include "asio.hpp"
#include "auth.hpp"

namespace sprayd::daemon {

class PeerLookup {
  public:
    using Identify = Peer (*)(int fd, gid_t control_gid);
    using Done = std::function<void(Peer)>;

    /// Lookups run on the thread that runs `background`; `done` callbacks on `io`'s thread.
    /// `identify_fn` is identify_peer but for tests.
    PeerLookup(boost::asio::io_context& io, boost::asio::io_context& background, gid_t control_gid,
               Identify identify_fn = identify_peer);

    /// Identifies the peer of `fd` (a connected Unix socket that stays open until `done`).
    void identify(int fd, Done done);

  private:
    boost::asio::io_context& io_;
    boost::asio::io_context& background_;
    gid_t control_gid_;
    Identify identify_;
};

}  // namespace sprayd::daemon
