// The export as a user runs it right after the thing they want to see: a job stopped a moment
// ago is in `sprayctl export --table jobs` with its stop time, whatever the history's commit
// interval.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "daemon_process.hpp"
#include "sprayctl_run.hpp"

using nlohmann::json;
using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::sprayctl;

namespace {

// The shipped configuration with the history committed as far apart as it may be (1 s): an
// export that read before the writer's next commit would miss the stop every time.
std::string slow_commits() {
    std::ifstream in(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const std::string from = "commit_interval_s = 0.5", to = "commit_interval_s = 1.0";
    const auto at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("etc/sprayd.toml has no " + from);
    return text.replace(at, from.size(), to);
}

}  // namespace

TEST(Walk2Export, AJobStoppedAMomentAgoIsExportedWithItsStopTime) {
    DaemonProcess d(slow_commits());
    for (int i = 1; i <= 4; ++i) {
        const std::string name = "Plot " + std::to_string(i);
        const CliRun start = sprayctl(d, {"job", "start", name});
        ASSERT_EQ(start.rc, 0) << start.err;
        const CliRun stop = sprayctl(d, {"job", "stop"});
        ASSERT_EQ(stop.rc, 0) << stop.err;
        const CliRun out = sprayctl(d, {"export", "--table", "jobs", "--format", "json"});
        ASSERT_EQ(out.rc, 0) << out.err;
        const json rows = json::parse(out.out);
        ASSERT_EQ(rows.size(), static_cast<std::size_t>(i)) << out.out;
        const json& last = rows.back();
        EXPECT_EQ(last["name"], name) << out.out;
        ASSERT_TRUE(last["stopped"].is_string()) << "run " << i << ": " << out.out;
        EXPECT_FALSE(last["stopped"].get<std::string>().empty()) << out.out;
    }
}

TEST(Walk2Export, TheEventOfASetPointIsExportedAtOnce) {
    DaemonProcess d(slow_commits());
    const CliRun set = sprayctl(d, {"set", "pressure", "3.7"});
    ASSERT_EQ(set.rc, 0) << set.err;
    const CliRun out = sprayctl(d, {"export", "--table", "events", "--format", "jsonl"});
    ASSERT_EQ(out.rc, 0) << out.err;
    EXPECT_NE(out.out.find("\"kind\":\"setpoint\""), std::string::npos) << out.out;
    EXPECT_NE(out.out.find("3.7"), std::string::npos) << out.out;
}
