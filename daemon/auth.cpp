#include "auth.hpp"

#include <grp.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace sprayd::daemon {

namespace {
// The user name of `uid`; empty when the passwd database does not know it.
std::string user_name(uid_t uid, gid_t* primary) {
    std::vector<char> buf(16384);
    passwd pw{};
    passwd* res = nullptr;
    if (getpwuid_r(uid, &pw, buf.data(), buf.size(), &res) != 0 || res == nullptr) return "";
    if (primary != nullptr) *primary = pw.pw_gid;
    return pw.pw_name;
}

std::vector<gid_t> groups_from_database(uid_t uid, gid_t gid) {
    gid_t primary = gid;
    const std::string name = user_name(uid, &primary);
    if (name.empty()) return {gid};
    int n = 64;
    std::vector<gid_t> groups(static_cast<std::size_t>(n));
    if (getgrouplist(name.c_str(), primary, groups.data(), &n) < 0) {
        groups.resize(static_cast<std::size_t>(n));
        if (getgrouplist(name.c_str(), primary, groups.data(), &n) < 0) n = 0;
    }
    groups.resize(static_cast<std::size_t>(std::max(n, 0)));
    return groups;
}
}  // namespace

gid_t lookup_group(const std::string& name) {
    std::vector<char> buf(16384);
    group g{};
    group* res = nullptr;
    if (getgrnam_r(name.c_str(), &g, buf.data(), buf.size(), &res) != 0 || res == nullptr)
        return static_cast<gid_t>(-1);
    return g.gr_gid;
}

std::vector<gid_t> peer_groups(int fd, uid_t uid, gid_t gid) {
#ifdef SO_PEERGROUPS
    std::vector<gid_t> groups(64);
    for (int attempt = 0; attempt < 2; ++attempt) {
        auto len = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
        if (getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &len) == 0) {
            groups.resize(len / sizeof(gid_t));
            return groups;
        }
        if (errno != ERANGE) break;              // ENOPROTOOPT: a kernel without it
        groups.resize(len / sizeof(gid_t) + 1);  // ERANGE sets len to the size needed
    }
#endif
    return groups_from_database(uid, gid);
}

Peer identify_peer(int fd, gid_t control_gid) {
    Peer p;
    ucred cred{};
    socklen_t len = sizeof cred;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) return p;  // no rights
    p.pid = cred.pid;
    p.uid = cred.uid;
    p.gid = cred.gid;
    p.user = user_name(cred.uid, nullptr);
    if (p.user.empty()) p.user = std::to_string(cred.uid);
    if (cred.uid == 0) {
        p.writer = true;
    } else if (control_gid != static_cast<gid_t>(-1)) {
        const auto groups = peer_groups(fd, cred.uid, cred.gid);
        p.writer = cred.gid == control_gid ||
                   std::find(groups.begin(), groups.end(), control_gid) != groups.end();
    }
    return p;
}

}  // namespace sprayd::daemon
