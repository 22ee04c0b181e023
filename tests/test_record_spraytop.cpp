// spraytop's field view (key f, docs/RECORD.md): the coverage picture the daemon keeps
// (CoverageRaster), the view drawn from a model, and spraytop in tmux against the real daemon
// after a field run on the simulated sprayer: the panel's values are status's, the map has
// the sprayed ground.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "input.hpp"
#include "record/coverage_raster.hpp"
#include "record_screen.hpp"
#include "screen.hpp"

using namespace std::chrono_literals;
using nlohmann::json;
using sprayd::record::CoverageRaster;
using sprayd::record::Ring;
using sprayd::test::DaemonProcess;
using sprayd::test::make_temp_dir;
using sprayd::test::run_command;
namespace st = sprayd::spraytop;

namespace {
Ring rect(double x0, double y0, double x1, double y1) {
    return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}
double raster_m2(const CoverageRaster& r) {
    return static_cast<double>(r.sprayed_cells()) * r.cell_m() * r.cell_m();
}
int braille_cells(const std::string& text) {
    int n = 0;
    for (const char32_t c : st::decode_utf8(text))
        if (c > 0x2800 && c <= 0x28FF) ++n;
    return n;
}
}  // namespace

TEST(RecordRaster, MarksTheCellsInsideAndStaysBounded) {
    CoverageRaster r(256, 0.5);
    EXPECT_TRUE(r.empty());
    r.add(rect(0, 0, 24, 10));  // 240 m^2 on the 0.5 m grid: exactly
    EXPECT_DOUBLE_EQ(r.cell_m(), 0.5);
    EXPECT_DOUBLE_EQ(raster_m2(r), 240.0);
    EXPECT_FALSE(r.at(-1, 0));
    // A strip 2 km long: the cells double until the picture holds it, area kept.
    for (int k = 0; k < 100; ++k)
        r.add(rect(0, 10 + 20.0 * k, 24, 30 + 20.0 * k));
    EXPECT_LE(r.cols(), 257);
    EXPECT_LE(r.rows(), 257);
    EXPECT_GE(r.cell_m(), 8.0);
    EXPECT_NEAR(raster_m2(r), 24.0 * 2010.0, 24.0 * 2010.0 * 0.35);  // 24 m on 8 m cells: 3 or 4
    // Nothing outside the strip: the cells west of it are empty.
    const auto o = r.origin();
    const int west_col = static_cast<int>(std::floor((-20.0 - o.x_m) / r.cell_m()));
    for (int row = 0; row < r.rows(); ++row)
        EXPECT_FALSE(r.at(west_col, row));
}

TEST(RecordSpraytop, FieldViewShowsTheJobAndItsMap) {
    st::Model m;
    st::Ui ui;
    const json status = {
        {"class", "status"},
        {"job",
         {{"name", "north field"},
          {"started", "2026-12-13T08:00:00.000Z"},
          {"area_ha", 0.7531},
          {"overlap_ha", 0.0123},
          {"gaps_ha", 0.0},
          {"volume_l", 150.62},
          {"area_from", "coverage"},
          {"field", "Achterveld 3"},
          {"operator", "ann"},
          {"products", {{{"name", "Capalo"}, {"dose", 1.2}, {"unit", "l/ha"}}}}}},
        {"position",
         {{"fix", "3d"}, {"lat_deg", 51.98}, {"lon_deg", 5.66}, {"hdop", 0.8}, {"satellites", 12}}}};
    st::apply_message(m, status, {});
    // The northern half of an 80 x 80 m square sprayed, the sprayer at its south-west corner
    // heading east: the view holds both.
    json cells = json::array();
    for (int r = 0; r < 8; ++r)
        cells.push_back(r < 4 ? "ff" : "00");
    st::apply_message(m,
                      {{"class", "job_map"},
                       {"cols", 8},
                       {"rows", 8},
                       {"cell_m", 10.0},
                       {"west_m", 0.0},
                       {"south_m", 0.0},
                       {"cells", cells},
                       {"position", {{"x_m", 1.0}, {"y_m", 1.0}, {"heading_deg", 90.0}}},
                       {"job", {{"name", "north field"}}}},
                      {});
    EXPECT_TRUE(m.record.map.at(0, 0));
    EXPECT_FALSE(m.record.map.at(0, 4));
    st::Now now;
    EXPECT_TRUE(st::handle_key(ui, m, 'f', now).empty());
    ASSERT_TRUE(ui.field);
    const std::string text = st::render(m, ui, 80, 24).text();
    for (const char* want : {"north field", "Achterveld 3", "ann", "Capalo 1.2 l/ha",
                             "0.7531 ha", "0.0123 ha", "150.62 L", "51.980000 N", "5.660000 E",
                             "3d HDOP 0.8 12 sat", "coverage, north up", "(f closes)", " m "})
        EXPECT_NE(text.find(want), std::string::npos) << want << "\n" << text;
    EXPECT_GT(braille_cells(text), 50) << text;
    // The key bar names f where it has room (at 80 columns q Quit fills it; help names f).
    EXPECT_NE(st::render(m, ui, 120, 30).text().find("f Gauges"), std::string::npos);
    EXPECT_NE(text.find("→"), std::string::npos) << text;  // heading east
    // The northern half sprayed: the top rows of the map have dots, the bottom ones none.
    const auto lines = st::render(m, ui, 80, 24).lines();
    int north = 0, south = 0;
    for (std::size_t y = 3; y < 12; ++y)
        north += braille_cells(lines[y]);
    for (std::size_t y = 13; y < 20; ++y)
        south += braille_cells(lines[y]);
    EXPECT_GT(north, 40);
    EXPECT_EQ(south, 0) << text;
    // f again: the gauges.
    st::handle_key(ui, m, 'f', now);
    EXPECT_EQ(st::render(m, ui, 80, 24).text().find("coverage, north up"), std::string::npos);
}

// spraytop in tmux against the real daemon: a field run of 2 rows x 100 m at 50 km/h.
TEST(RecordSpraytop, FieldViewAfterAFieldRun) {
    if (run_command({"tmux", "-V"}) != 0) GTEST_SKIP() << "tmux is not installed";
    const std::string dir = make_temp_dir();
    const std::string sc = dir + "/scenario.toml";
    std::ofstream(sc) << "name = \"field view\"\n[track]\nstart_lat_deg = 51.98\n"
                         "start_lon_deg = 5.66\nheading_deg = 0\nrow_length_m = 100\nrows = 2\n"
                         "row_spacing_m = 24\n[[speed]]\nt_s = 0\nkmh = 0\n[[speed]]\nt_s = 2\n"
                         "kmh = 0\n[[speed]]\nt_s = 3\nkmh = 50\n[[sections]]\nt_s = 0\n"
                         "on = [1, 2, 3, 4, 5, 6]\n";
    DaemonProcess d("", {"--scenario", sc});
    sprayd::tui::Client c(d.socket());
    ASSERT_EQ(c.request({{"class", "job"},
                         {"action", "start"},
                         {"name", "north field"},
                         {"crop", "winter wheat"},
                         {"products", {{{"name", "Capalo"}, {"dose", 1.2}}}}})
                  .value("ok", false),
              true);
    c.request({{"class", "set_pressure"}, {"bar", 3.0}});
    c.request({{"class", "set_mode"}, {"mode", "pressure"}});
    auto tmux = [&](std::vector<std::string> args, std::string* out = nullptr) {
        args.insert(args.begin(), {"tmux", "-S", dir + "/tmux.sock", "-f", "/dev/null"});
        return run_command(args, out, nullptr, dir);
    };
    ASSERT_EQ(tmux({"new-session", "-d", "-s", "top", "-x", "80", "-y", "24",
                    "env LANG=C.UTF-8 LC_ALL=C.UTF-8 TZ=UTC " SPRAYD_BIN_DIR
                    "/spraytop --socket " + d.socket()}),
              0);
    auto capture = [&] {
        std::string out;
        tmux({"capture-pane", "-p", "-t", "top"}, &out);
        return out;
    };
    auto shows = [&](const std::string& want) {
        std::string screen;
        for (int i = 0; i < 100; ++i) {
            screen = capture();
            if (screen.find(want) != std::string::npos) return screen;
            std::this_thread::sleep_for(100ms);
        }
        ADD_FAILURE() << "no \"" << want << "\" on\n" << screen;
        return screen;
    };
    shows("? Help");
    tmux({"send-keys", "-t", "top", "?"});
    shows("field view: the job's record and its coverage map");
    tmux({"send-keys", "-t", "top", "Escape"});
    tmux({"send-keys", "-t", "top", "f"});
    shows("coverage, north up");
    // To the end of the track (200 m and a turn of pi x 12 m at 50 km/h, ~20 s): the receiver
    // then reports speed 0, and the totals stand still.
    json st;
    for (int i = 0; i < 400; ++i) {
        st = c.request({{"class", "status"}});
        if (st["uptime_s"].get<double>() > 10.0 && st["position"].value("speed_kmh", -1.0) == 0.0)
            break;
        std::this_thread::sleep_for(100ms);
    }
    ASSERT_EQ(st["job"]["area_from"], "coverage") << st.dump();
    std::this_thread::sleep_for(1500ms);  // a status and a map since
    st = c.request({{"class", "status"}});
    char area[64], volume[64];
    std::snprintf(area, sizeof area, "area      %.4f ha", st["job"]["area_ha"].get<double>());
    std::snprintf(volume, sizeof volume, "volume    %.2f L", st["job"]["volume_l"].get<double>());
    const std::string screen = shows(area);
    for (const std::string& want : {std::string("north field"), std::string("winter wheat"),
                                   std::string("Capalo 1.2 l/ha"), std::string(volume),
                                   std::string("fix       3d HDOP 0.8 12 sat"),
                                   std::string(" m ─")})
        EXPECT_NE(screen.find(want), std::string::npos) << want << "\n" << screen;
    // 2 x 100 m x 24 m and the turn, on a map of 48 x 18 characters: most of its cells.
    EXPECT_GT(braille_cells(screen), 150) << screen;
    // And larger.
    tmux({"resize-window", "-t", "top", "-x", "160", "-y", "50"});
    std::this_thread::sleep_for(1500ms);
    EXPECT_GT(braille_cells(capture()), 600) << capture();
    EXPECT_NE(capture().find("f Gauges"), std::string::npos) << capture();
    tmux({"kill-server"});
    std::filesystem::remove_all(dir);
}
