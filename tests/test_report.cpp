// The job report rendered by a real browser: the page written by `sprayctl export --format
// report`, its text holding what the history holds (totals, record, local times, the job's
// alarms and events and no others), nothing fetched from outside, and headless Chromium's
// screenshot of it decoded (libpng): its size, not blank, and the map in the colours of the
// rates the rows were sprayed at.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "export_readers.hpp"
#include "history/schema.hpp"
#include "history/sqlite.hpp"
#include "record/as_applied.hpp"
#include "record/report_stats.hpp"
#include "record/report_svg.hpp"
#include "record_job_fixture.hpp"

using namespace sprayd;
using namespace sprayd::testing;
namespace fs = std::filesystem;

namespace {
const std::string kSprayctl = SPRAYD_BIN_DIR "/sprayctl";
constexpr int kWidth_px = 1000, kHeight_px = 1700;

__attribute__((format(printf, 1, 2))) std::string fmt(const char* f, ...) {
    va_list ap;
    va_start(ap, f);
    char buf[64];
    std::vsnprintf(buf, sizeof buf, f, ap);
    va_end(ap);
    return buf;
}

struct Rgb {
    unsigned w = 0, h = 0;
    std::vector<unsigned char> px;  // 3 bytes a pixel, rows top down
};

Rgb read_png(const fs::path& p) {
    Rgb out;
    png_image img{};
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, p.c_str())) return out;
    img.format = PNG_FORMAT_RGB;
    out.px.resize(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, nullptr, out.px.data(), 0, nullptr)) {
        png_image_free(&img);
        return {};
    }
    out.w = img.width;
    out.h = img.height;
    return out;
}

// Pixels within 3 of "#rrggbb" in each channel.
std::size_t count_colour(const Rgb& img, const std::string& hex) {
    const auto c = [&](int i) { return std::stoi(hex.substr(1 + 2 * static_cast<std::size_t>(i), 2), nullptr, 16); };
    std::size_t n = 0;
    for (std::size_t i = 0; i + 2 < img.px.size(); i += 3)
        if (std::abs(img.px[i] - c(0)) <= 3 && std::abs(img.px[i + 1] - c(1)) <= 3 &&
            std::abs(img.px[i + 2] - c(2)) <= 3)
            ++n;
    return n;
}

struct Report {
    ExportTempDir dir;
    FixtureJob job;
    fs::path db, html;
    std::string text;
};

void write_report(Report& r) {
    r.db = r.dir.path / "history.db";
    r.job = write_fixture_job(r.db.string());
    r.html = r.dir.path / "job1.html";
    const auto e = run_command("env TZ=Europe/Amsterdam " + kSprayctl +
                               " export --job 1 --format report --db " + r.db.string() + " -o " +
                               r.html.string());
    ASSERT_EQ(e.exit_code, 0) << e.output;
    std::ifstream in(r.html);
    std::stringstream ss;
    ss << in.rdbuf();
    r.text = ss.str();
}

bool has(const std::string& text, const std::string& s) {
    return text.find(s) != std::string::npos;
}
}  // namespace

TEST(Report, HoldsTheHistorysTotalsRecordAndLog) {
    Report r;
    write_report(r);
    const std::string& t = r.text;
    history::Db db = history::open_read_only(r.db.string());
    auto real = [&](const char* sql) { return std::stod(db.scalar_text(sql)); };
    EXPECT_TRUE(has(t, fmt("%.3f ha", real("SELECT area_ha FROM jobs WHERE id = 1")))) << t;
    EXPECT_TRUE(has(t, fmt("%.3f ha", real("SELECT overlap_ha FROM jobs WHERE id = 1"))));
    EXPECT_TRUE(has(t, fmt("%.3f ha", real("SELECT gaps_ha FROM jobs WHERE id = 1"))));
    EXPECT_TRUE(has(t, fmt("%.1f L", real("SELECT volume_l FROM jobs WHERE id = 1"))));
    // Every sprayed step covers the same ground: the area-weighted mean is the steps' mean.
    const double mean = real(
        "SELECT avg(a.actual_rate_lha) FROM positions a JOIN positions b ON b.t_ms = a.t_ms + "
        "200 WHERE a.fix >= 2 AND b.fix >= 2 AND a.sections = 63");
    EXPECT_TRUE(has(t, fmt("mean %.1f L/ha, spread", mean))) << mean;
    for (const char* s :
         {"north &lt;headland&gt; &amp; co", "Achterveld 3", "winter wheat", "Capalo: 1.2 l/ha",
          "Ammonium sulphate: 2.5 kg/ha", "alice", "200 L/ha", "wind 2 m/s from the west",
          "2026-11-30 01:53:20 CET (+01:00)", "665 (10 without a fix)", "pressure_low",
          "pressure 1.2 bar, below 1.5 bar", "<td>mode</td>", "180 &#8211; 190 L/ha",
          "<svg class=\"map\"", "<svg class=\"histogram\"", "@media print"})
        EXPECT_TRUE(has(t, s)) << s;
    // The stop is the last position: 3 rows, 2 turns at 10 km/h, to the 200 ms.
    EXPECT_TRUE(has(t, "Stopped</th><td>2026-11-30 01:55:32 CET (+01:00)")) << r.job.end_ms;
    for (const char* s : {"<headland>", "supply_low", "after the job"})
        EXPECT_FALSE(has(t, s)) << s;
    // Self-contained: nothing is loaded from anywhere.
    for (const char* s : {"http:", "https:", "src=", "<link", "url(", "@import", "<script"})
        EXPECT_FALSE(has(t, s)) << s;
}

TEST(Report, ChromiumRendersTheMapInTheRatesColours) {
    Report r;
    write_report(r);
    const fs::path png = r.dir.path / "job1.png";
    const fs::path home = r.dir.path / "home";
    fs::create_directories(home);
    const auto c = run_command(
        "env HOME=" + home.string() + " chromium --headless --no-sandbox --disable-gpu " +
            "--hide-scrollbars --no-first-run --no-default-browser-check --disable-extensions " +
            "--user-data-dir=" + (r.dir.path / "profile").string() + " --window-size=" +
            std::to_string(kWidth_px) + "," + std::to_string(kHeight_px) +
            " --screenshot=" + png.string() + " file://" + r.html.string(),
        120);
    ASSERT_EQ(c.exit_code, 0) << "chromium (scripts/setup installs it):\n" << c.output;
    const Rgb img = read_png(png);
    ASSERT_EQ(img.w, static_cast<unsigned>(kWidth_px));
    ASSERT_EQ(img.h, static_cast<unsigned>(kHeight_px));
    std::size_t ink = 0;
    for (std::size_t i = 0; i + 2 < img.px.size(); i += 3)
        if (img.px[i] < 235 || img.px[i + 1] < 235 || img.px[i + 2] < 235) ++ink;
    const double pixels = static_cast<double>(img.w) * img.h;
    EXPECT_GT(static_cast<double>(ink) / pixels, 0.08) << "a blank page";
    // Rows at 180, 200 and 220 L/ha: classes 1, 3 and 5 of 180..230 by 10 (viridis 0, 3, 6 of
    // 6); classes 2 and 4 are on the legend's swatches (30 x 16 px) only.
    for (const char* used : {"#440154", "#21918c", "#fde725"})
        EXPECT_GT(count_colour(img, used), 20000u) << used;
    std::printf("%u x %u px, %.1f %% inked; px of #440154 %zu, #21918c %zu, #fde725 %zu, "
                "#31688e %zu, #90d743 %zu\n",
                img.w, img.h, static_cast<double>(ink) / pixels * 100.0,
                count_colour(img, "#440154"), count_colour(img, "#21918c"),
                count_colour(img, "#fde725"), count_colour(img, "#31688e"),
                count_colour(img, "#90d743"));
    for (const char* unused : {"#31688e", "#90d743"}) {
        EXPECT_GT(count_colour(img, unused), 300u) << unused << " (the legend)";
        EXPECT_LT(count_colour(img, unused), 1000u) << unused;
    }
}

// A start-up strip at ten times the rate and a short one at a tenth must not squeeze the field
// into one colour: the classes cover 90 % of the area, the end classes hold the rest and say so.
TEST(Report, RateClassesFollowTheAreaNotTheOutliers) {
    record::AsApplied map;
    auto strip = [&](double rate_lha, double area_m2) {
        record::AppliedStrip s;
        s.applied_rate_lha = rate_lha;
        s.target_rate_lha = 200.0;
        s.area_m2 = area_m2;
        map.strips.push_back(s);
    };
    for (int i = 0; i < 50; ++i) {
        strip(190.0 + i % 5 * 5.0, 100.0);  // 190 to 210 L/ha over 5000 m^2
    }
    strip(1800.0, 20.0);  // the first metres, before the pressure came
    strip(20.0, 10.0);
    const auto classes = record::rate_classes(map);
    ASSERT_FALSE(classes.empty());
    EXPECT_LE(classes.front().from_lha, 190.0);
    EXPECT_GE(classes.front().from_lha, 180.0);
    EXPECT_GT(classes.back().to_lha, 210.0);
    EXPECT_LE(classes.back().to_lha, 220.0);
    EXPECT_TRUE(classes.front().open_below);
    EXPECT_TRUE(classes.back().open_above);
    EXPECT_EQ(record::class_of(classes, 1800.0), classes.size() - 1);
    EXPECT_EQ(record::class_of(classes, 20.0), 0u);
    const std::string legend = record::legend_svg(classes);
    EXPECT_NE(legend.find(fmt("%g L/ha and more", classes.back().from_lha)), std::string::npos)
        << legend;
    EXPECT_NE(legend.find(fmt("below %g L/ha", classes.front().to_lha)), std::string::npos)
        << legend;
    // Without outliers, closed classes from the lowest to the highest rate.
    map.strips.resize(50);
    const auto plain = record::rate_classes(map);
    EXPECT_FALSE(plain.front().open_below);
    EXPECT_FALSE(plain.back().open_above);
    EXPECT_EQ(plain.front().from_lha, 190.0);
    EXPECT_EQ(record::legend_svg(plain).find("and more"), std::string::npos);
}
