// The monitor tier as installed: the runtime directory and socket with the modes the unit and
// tmpfiles give them, other users connecting (forked children that setuid to nobody), and
// writes decided from the peer's credentials and its own groups.
#include <grp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "auth.hpp"
#include "peer_lookup.hpp"

using namespace sprayd::daemon;

namespace {
constexpr uid_t kNobody = 65534;
constexpr gid_t kNogroup = 65534;
constexpr gid_t kControl = 4242;  // stands for group sprayd: no user has it in /etc/group

std::string make_dir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sprayd-auth-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    return tmpl;
}

std::string read_file(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The runtime directory's mode as the shipped unit and tmpfiles.d set it (they must agree).
mode_t installed_directory_mode() {
    std::smatch m;
    const std::string unit = read_file(SPRAYD_SOURCE_DIR "/systemd/sprayd.service.in");
    const std::string tmpfiles = read_file(SPRAYD_SOURCE_DIR "/systemd/sprayd.tmpfiles");
    EXPECT_TRUE(std::regex_search(unit, m, std::regex("\nRuntimeDirectoryMode=(0[0-7]+)")));
    const std::string from_unit = m[1];
    EXPECT_TRUE(std::regex_search(tmpfiles, m, std::regex("\nd /run/sprayd (0[0-7]+) ")));
    EXPECT_EQ(std::string(m[1]), from_unit);
    return static_cast<mode_t>(std::stoul(from_unit, nullptr, 8));
}

struct Listener {
    Listener() : dir(make_dir()) {
        ::chmod(dir.c_str(), installed_directory_mode());
        path = dir + "/sprayd.sock";
        fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
        EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
        EXPECT_EQ(::listen(fd, 8), 0);
        ::chmod(path.c_str(), 0666);  // as the server makes it
    }
    ~Listener() {
        ::close(fd);
        std::filesystem::remove_all(dir);
    }
    // Forks a child that takes `uid`, `gid` and `groups`, connects and waits for the verdict;
    // returns the peer as sprayd sees it (uid -1 when the child could not connect).
    Peer connect_as(uid_t uid, gid_t gid, const std::vector<gid_t>& groups) {
        const pid_t child = ::fork();
        if (child == 0) {
            if (::setgroups(groups.size(), groups.data()) != 0 || ::setgid(gid) != 0 ||
                ::setuid(uid) != 0)
                ::_exit(2);
            const int c = ::socket(AF_UNIX, SOCK_STREAM, 0);
            sockaddr_un a{};
            a.sun_family = AF_UNIX;
            std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
            if (::connect(c, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) ::_exit(3);
            char b;
            // Until the parent has looked; its result is not needed (and a fortified read must
            // have it used: a (void) cast does not count).
            if (::read(c, &b, 1) < 0) ::_exit(0);
            ::_exit(0);
        }
        Peer p;
        pollfd pf{fd, POLLIN, 0};
        if (::poll(&pf, 1, 3000) == 1) {
            const int s = ::accept(fd, nullptr, nullptr);
            p = identify_peer(s, kControl);
            ::close(s);
        }
        int status = 0;
        ::waitpid(child, &status, 0);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
            << "the child could not connect (exit " << WEXITSTATUS(status) << ")";
        return p;
    }
    std::string dir, path;
    int fd = -1;
};
}  // namespace

TEST(Auth, EveryLocalUserReachesTheSocketAndOnlyReads) {
    ASSERT_EQ(::geteuid(), 0u) << "this test needs root to take other uids";
    Listener l;
    const Peer p = l.connect_as(kNobody, kNogroup, {});
    EXPECT_EQ(p.uid, kNobody);
    EXPECT_FALSE(p.writer);
}

TEST(Auth, TheControlGroupAmongThePeersOwnGroupsMayWrite) {
    ASSERT_EQ(::geteuid(), 0u);
    Listener l;
    // A supplementary group the group database does not list for the user: only the peer's
    // own credentials (SO_PEERGROUPS) know it.
    const Peer member = l.connect_as(kNobody, kNogroup, {kNogroup, kControl});
    EXPECT_EQ(member.uid, kNobody);
    EXPECT_TRUE(member.writer);
    // The control group as the peer's gid.
    EXPECT_TRUE(l.connect_as(kNobody, kControl, {}).writer);
    // And the group database alone does not make one: nobody is no member of 4242.
    EXPECT_FALSE(l.connect_as(kNobody, kNogroup, {kNogroup}).writer);
    EXPECT_TRUE(l.connect_as(0, 0, {}).writer);  // root
}

TEST(Auth, PeerGroupsAreThePeersOwn) {
    ASSERT_EQ(::geteuid(), 0u);
    int sv[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    std::vector<gid_t> mine(static_cast<std::size_t>(::getgroups(0, nullptr)));
    ASSERT_EQ(::getgroups(static_cast<int>(mine.size()), mine.data()),
              static_cast<int>(mine.size()));
    auto got = peer_groups(sv[0], ::getuid(), ::getgid());
    std::sort(mine.begin(), mine.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, mine);
    ::close(sv[0]);
    ::close(sv[1]);
}

namespace {
// A directory service that takes its time (LDAP over a slow link): 400 ms per peer.
Peer slow_identify(int fd, gid_t control_gid) {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    return identify_peer(fd, control_gid);
}
}  // namespace

TEST(Auth, ASlowGroupDatabaseDoesNotHoldUpTheIoThread) {
    boost::asio::io_context io, background;
    auto guard = boost::asio::make_work_guard(background);
    std::thread worker([&] { background.run(); });
    PeerLookup lookups(io, background, kControl, slow_identify);
    int sv[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    // The io thread's 10 ms tick (watchdog, watchers) goes on while the peer is looked up.
    int ticks = 0;
    bool done = false;
    Peer got;
    boost::asio::steady_timer timer(io);
    std::function<void()> tick = [&] {
        timer.expires_after(std::chrono::milliseconds(10));
        timer.async_wait([&](boost::system::error_code ec) {
            if (ec || done) return;
            ++ticks;
            tick();
        });
    };
    tick();
    lookups.identify(sv[0], [&](Peer p) {
        got = std::move(p);
        done = true;
        timer.cancel();
    });
    const auto t0 = std::chrono::steady_clock::now();
    while (!done && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
        io.run_one_for(std::chrono::milliseconds(100));
    ASSERT_TRUE(done);
    EXPECT_EQ(got.uid, ::geteuid());
    EXPECT_EQ(got.pid, ::getpid());
    // 400 ms at one tick per 10 ms: 40, fewer on a loaded machine; none if the lookup had run
    // on the io thread.
    EXPECT_GE(ticks, 20) << "the io thread waited for the lookup";
    guard.reset();
    worker.join();
    ::close(sv[0]);
    ::close(sv[1]);
}
