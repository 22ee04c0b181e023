// sprayctl as a new user reads it: `set --help` and sprayctl(1) say the number may carry its
// unit, a number typed without the word it sets gets the command it takes, and the gains come
// with their units in `status` and `gains --help`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "sprayctl_run.hpp"
#include "wording.hpp"

using sprayd::test::CliRun;
using sprayd::test::DaemonProcess;
using sprayd::test::make_temp_dir;
using sprayd::test::run_command;
using sprayd::test::sprayctl;

namespace {

struct TempDir {
    std::string path = make_temp_dir();
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

// sprayctl without a daemon (a socket that is not there): the exit code and what it printed.
CliRun offline(const TempDir& t, std::vector<std::string> args) {
    std::vector<std::string> argv = {SPRAYD_BIN_DIR "/sprayctl", "--socket", t.path + "/none.sock"};
    argv.insert(argv.end(), args.begin(), args.end());
    CliRun r;
    r.rc = run_command(argv, &r.out, &r.err, t.path);
    return r;
}

}  // namespace

TEST(Walk2Sprayctl, SetHelpAndTheManPageSayTheNumberMayCarryItsUnit) {
    TempDir t;
    const CliRun help = offline(t, {"set", "--help"});
    EXPECT_EQ(help.rc, 0);
    EXPECT_NE(help.out.find("The number may carry its unit: set pressure 3bar, set pressure 3,5 "
                            "bar, set rate 150L/ha, set speed 6km/h."),
              std::string::npos)
        << help.out;
    EXPECT_NE(help.out.find("(set pressure 45psi: 45 psi = 3.103 bar)"), std::string::npos)
        << help.out;
    // What the help says is what sprayctl does.
    const CliRun psi = offline(t, {"set", "pressure", "45psi"});
    EXPECT_EQ(psi.rc, 2);
    EXPECT_NE(psi.err.find("(45 psi = 3.103 bar)"), std::string::npos) << psi.err;
    std::ifstream man(SPRAYD_SOURCE_DIR "/docs/man/sprayctl.1");
    std::stringstream ss;
    ss << man.rdbuf();
    const std::string page = ss.str();
    for (const char* said : {"its unit may follow it", "set pressure 3bar", "set pressure 45psi",
                             "45 psi = 3.103 bar"})
        EXPECT_NE(page.find(said), std::string::npos) << said;
}

TEST(Walk2Sprayctl, ANumberWithoutTheWordItSetsIsToldTheCommand) {
    TempDir t;
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"set", "3bar"}, "say what 3bar sets: sprayctl set pressure 3bar"},
        {{"set", "3", "bar"}, "say what 3 bar sets: sprayctl set pressure 3 bar"},
        {{"set", "45psi"}, "say what 45psi sets: sprayctl set pressure 45psi"},
        {{"set", "150", "L/ha"}, "say what 150 L/ha sets: sprayctl set rate 150 L/ha"},
        {{"set", "6km/h"}, "say what 6km/h sets: sprayctl set speed 6km/h"},
        {{"set", "3"},
         "say what 3 sets: sprayctl set pressure 3 (bar), set rate 3 (L/ha) or set speed 3 "
         "(km/h)"},
    };
    for (const auto& [args, said] : cases) {
        const CliRun r = offline(t, args);
        EXPECT_EQ(r.rc, 2) << args[1];
        EXPECT_NE(r.err.find("sprayctl set: " + said), std::string::npos) << r.err;
    }
    // The word still takes the number as before.
    EXPECT_NE(offline(t, {"set", "pressure"}).err.find("usage: sprayctl set pressure BAR"),
              std::string::npos);
}

TEST(Walk2Sprayctl, TheGainsComeWithTheirUnits) {
    TempDir t;
    const CliRun help = offline(t, {"gains", "--help"});
    EXPECT_NE(help.out.find("E=VALUE a=VALUE hhat=VALUE (any of them; E and a in 1/s, hhat in s)"),
              std::string::npos)
        << help.out;
    DaemonProcess d;
    const CliRun st = sprayctl(d, {"status"});
    ASSERT_EQ(st.rc, 0) << st.err;
    EXPECT_NE(st.out.find("paper-smc gains E=1.6 1/s a=10 1/s hhat=0 s (E must stay below 6.83 "
                          "1/s: Theorem 2"),
              std::string::npos)
        << st.out;
}

TEST(Walk2Sprayctl, AnAcknowledgementReadsAsWordsNotAJsonList) {
    DaemonProcess d;
    const CliRun ack = sprayctl(d, {"ack"});
    ASSERT_EQ(ack.rc, 0) << ack.err;
    const CliRun h = sprayctl(d, {"history", "--span", "60"});
    ASSERT_EQ(h.rc, 0) << h.err;
    EXPECT_NE(h.out.find("ack          root       nothing to clear\n"), std::string::npos) << h.out;
    EXPECT_EQ(h.out.find("[]"), std::string::npos) << h.out;
    // The stored event keeps the list (exports and scripts read it).
    const CliRun ex = sprayctl(d, {"export", "--table", "events", "--format", "jsonl"});
    EXPECT_NE(ex.out.find(R"("kind":"ack")"), std::string::npos) << ex.out;
    EXPECT_NE(ex.out.find(R"("new":"[]")"), std::string::npos) << ex.out;
    // A list that cleared some and left one, as the daemon writes it.
    EXPECT_EQ(sprayd::tui::ack_event_text(R"(["pressure_low","sensor_fault"])",
                                          R"(still active: ["overpressure"])"),
              "cleared pressure_low, sensor_fault; still active: overpressure");
}
