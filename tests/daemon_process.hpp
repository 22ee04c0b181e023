// Starts the real sprayd on the simulated sprayer in a temporary directory, as the end-to-end
// tests need it: its own socket, database and log, stopped and cleaned up at the end.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace sprayd::test {

inline std::string make_temp_dir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sprayd-test-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    ::chmod(tmpl.c_str(), 0755);  // other users (the read-only test) may reach the socket
    return tmpl;
}

// Polls `ok` every 10 ms until it holds (true) or `limit` has passed (false).
template <class F>
bool wait_for(F&& ok, std::chrono::milliseconds limit) {
    const auto t0 = std::chrono::steady_clock::now();
    while (!ok()) {
        if (std::chrono::steady_clock::now() - t0 > limit) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
}

inline int run_command(const std::vector<std::string>& argv, std::string* out = nullptr,
                       std::string* err = nullptr, const std::string& dir = "/tmp") {
    const std::string o = dir + "/cmd.out", e = dir + "/cmd.err";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, o.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, e.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const auto& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    int status = 0;
    ::waitpid(pid, &status, 0);
    auto slurp = [](const std::string& f) {
        std::ifstream in(f);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    if (out) *out = slurp(o);
    if (err) *err = slurp(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class DaemonProcess {
  public:
    /// `config_text` empty: the shipped etc/sprayd.toml.
    /// `db` empty: a history.db in the daemon's temporary directory. `prefix`: a command that
    /// runs sprayd (e.g. {"prlimit", "--fsize=65536", "--"}). `realtime`: the loop on
    /// SCHED_FIFO with mlockall, as the shipped unit runs it (needs root).
    explicit DaemonProcess(const std::string& config_text = "", std::vector<std::string> extra = {},
                           std::vector<std::string> env = {}, std::string db = "",
                           std::vector<std::string> prefix = {}, bool realtime = false)
        : dir_(make_temp_dir()) {
        db_ = db.empty() ? dir_ + "/history.db" : db;
        socket_ = dir_ + "/sprayd.sock";
        std::string config = SPRAYD_SOURCE_DIR "/etc/sprayd.toml";
        if (!config_text.empty()) {
            config = dir_ + "/sprayd.toml";
            std::ofstream(config) << config_text;
        }
        std::vector<std::string> argv = prefix;
        const std::vector<std::string> own = {SPRAYD_BIN_DIR "/sprayd",
                                              "--sim",
                                              "--no-rt",
                                              "--config",
                                              config,
                                              "--socket",
                                              socket_,
                                              "--db",
                                              db_};
        argv.insert(argv.end(), own.begin(), own.end());
        if (realtime) argv.erase(argv.end() - 7);  // "--no-rt"
        argv.insert(argv.end(), extra.begin(), extra.end());
        std::vector<std::string> envs;
        for (char** e = environ; *e; ++e) {
            const std::string kv = *e;
            if (kv.rfind("NOTIFY_SOCKET=", 0) == 0 || kv.rfind("WATCHDOG_", 0) == 0) continue;
            envs.push_back(kv);
        }
        envs.insert(envs.end(), env.begin(), env.end());
        std::vector<char*> args, envp;
        for (auto& a : argv)
            args.push_back(a.data());
        args.push_back(nullptr);
        for (auto& e : envs)
            envp.push_back(e.data());
        envp.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        const std::string log = dir_ + "/sprayd.log";
        posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&fa, 1, 2);
        if (posix_spawnp(&pid_, args[0], &fa, nullptr, args.data(), envp.data()) != 0)
            throw std::runtime_error("cannot start sprayd");
        posix_spawn_file_actions_destroy(&fa);
        wait_ready();
    }
    ~DaemonProcess() {
        if (pid_ > 0) stop(SIGKILL);
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    /// Sends `sig` and waits (up to 10 s); returns the exit status, or -1 if it did not exit.
    int stop(int sig = SIGTERM) {
        if (pid_ <= 0) return -1;
        ::kill(pid_, sig);
        int status = 0;
        for (int i = 0; i < 1000; ++i) {
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
        return -1;
    }
    std::string log() const {
        std::ifstream in(dir_ + "/sprayd.log");
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    }
    const std::string& socket() const { return socket_; }
    const std::string& dir() const { return dir_; }
    const std::string& db() const { return db_; }
    pid_t pid() const { return pid_; }

  private:
    void wait_ready() {
        for (int i = 0; i < 500; ++i) {
            const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
            sockaddr_un a{};
            a.sun_family = AF_UNIX;
            std::snprintf(a.sun_path, sizeof a.sun_path, "%s", socket_.c_str());
            const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
            ::close(fd);
            if (ok) return;
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                throw std::runtime_error("sprayd exited at start:\n" + log());
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        throw std::runtime_error("sprayd did not open its socket in 5 s:\n" + log());
    }

    std::string dir_;
    std::string db_;
    std::string socket_;
    pid_t pid_ = -1;
};

}  // namespace sprayd::test
