#include "auth.hpp"

#include <grp.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <vector>

namespace sprayd::daemon {

gid_t lookup_group(const std::string& name) {
    std::vector<char> buf(16384);
    group g{};
    group* res = nullptr;
    if (getgrnam_r(name.c_str(), &g, buf.data(), buf.size(), &res) != 0 || res == nullptr)
        return static_cast<gid_t>(-1);
    return g.gr_gid;
}

Peer identify_peer(int fd, gid_t control_gid) {
    Peer p;
    ucred cred{};
    socklen_t len = sizeof cred;
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) return p;  // no rights
    p.pid = cred.pid;
    p.uid = cred.uid;
    p.gid = cred.gid;
    p.user = std::to_string(cred.uid);
    std::vector<char> buf(16384);
    passwd pw{};
    passwd* res = nullptr;
    const bool known = getpwuid_r(cred.uid, &pw, buf.data(), buf.size(), &res) == 0 && res;
    if (known) p.user = pw.pw_name;
    if (cred.uid == 0) {
        p.writer = true;
    } else if (control_gid != static_cast<gid_t>(-1)) {
        if (cred.gid == control_gid) {
            p.writer = true;
        } else if (known) {
            // Supplementary groups as the group database lists them for this user.
            int n = 64;
            std::vector<gid_t> groups(static_cast<std::size_t>(n));
            if (getgrouplist(pw.pw_name, pw.pw_gid, groups.data(), &n) < 0) {
                groups.resize(static_cast<std::size_t>(n));
                getgrouplist(pw.pw_name, pw.pw_gid, groups.data(), &n);
            }
            for (int i = 0; i < n; ++i)
                if (groups[static_cast<std::size_t>(i)] == control_gid) p.writer = true;
        }
    }
    return p;
}

}  // namespace sprayd::daemon
