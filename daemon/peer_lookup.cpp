#include "peer_lookup.hpp"

namespace sprayd::daemon {

namespace asio = boost::asio;

PeerLookup::PeerLookup(asio::io_context& io, asio::io_context& background, gid_t control_gid,
                       Identify identify_fn)
    : io_(io), background_(background), control_gid_(control_gid), identify_(identify_fn) {}

void PeerLookup::identify(int fd, Done done) {
    // Nothing of this object is used on the background thread: it may be gone by then.
    asio::post(background_, [&io = io_, fn = identify_, gid = control_gid_, fd,
                             done = std::move(done)]() mutable {
        Peer p = fn(fd, gid);
        asio::post(io,
                   [p = std::move(p), done = std::move(done)]() mutable { done(std::move(p)); });
    });
}

}  // namespace sprayd::daemon
