// The history bridge: what the loop's queues lost on the way to the io thread is shown in
// `status` and raises history_failing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon_config.hpp"
#include "history/writer.hpp"
#include "history_bridge.hpp"
#include "time_base.hpp"

namespace fs = std::filesystem;
using namespace sprayd;
using nlohmann::json;

namespace {
struct TempDir {
    TempDir() {
        std::string t = (fs::temp_directory_path() / "sprayd-bridge-XXXXXX").string();
        EXPECT_NE(::mkdtemp(t.data()), nullptr);
        path = t;
    }
    ~TempDir() { fs::remove_all(path); }
    std::string path;
};

bool failing(const daemon::HistoryBridge& b) {
    json list = json::array();
    b.add_soft_alarm_codes(list);
    return list == json::array({"history_failing"});
}
}  // namespace

TEST(HistoryBridge, LossesBetweenTheLoopAndTheIoThreadAreShownAndRaiseHistoryFailing) {
    TempDir d;
    history::Writer w(history::WriterConfig{d.path + "/h.db"});
    w.open();
    daemon::DaemonConfig cfg;
    daemon::TimeBase clock;
    daemon::HistoryBridge b(cfg, &w, clock);
    auto t = std::chrono::steady_clock::now();
    b.check(t, 1.0);
    EXPECT_FALSE(failing(b));
    EXPECT_EQ(b.status_json()["samples_dropped"], 0u);
    EXPECT_EQ(b.status_json()["events_dropped"], 0u);

    b.loop_losses(3, 1, 2.0);
    t += std::chrono::seconds(1);
    b.check(t, 2.0);
    EXPECT_TRUE(failing(b));
    EXPECT_EQ(b.status_json()["samples_dropped"], 3u);
    EXPECT_EQ(b.status_json()["events_dropped"], 1u);

    b.loop_losses(3, 1, 61.0);  // nothing new: cleared a minute after the last loss
    t += std::chrono::seconds(1);
    b.check(t, 61.0);
    EXPECT_TRUE(failing(b));
    t += std::chrono::seconds(1);
    b.check(t, 62.5);
    EXPECT_FALSE(failing(b));
    EXPECT_EQ(b.status_json()["events_dropped"], 1u);
}
