// The ISOXML export's parts without a daemon: the binary time log record byte by byte, the
// local date and time as the standard counts them, the task data of a small job (a gap in the
// fix, the running totals, text that XML must escape) and the zip.
#include <gtest/gtest.h>
#include <zip.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>

#include "record/isoxml.hpp"
#include "record/isoxml_bin.hpp"

namespace x = sprayd::record::isoxml;
namespace r = sprayd::record;

namespace {
// The time zone for one test, given as a POSIX rule (no zone database needed).
struct Zone {
    std::string old;
    bool had = false;
    explicit Zone(const char* tz) {
        if (const char* o = std::getenv("TZ")) {
            old = o;
            had = true;
        }
        ::setenv("TZ", tz, 1);
        ::tzset();
    }
    ~Zone() {
        if (had) {
            ::setenv("TZ", old.c_str(), 1);
        } else {
            ::unsetenv("TZ");
        }
        ::tzset();
    }
};

std::string temp_dir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sprayd-isoxml-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    return tmpl;
}

std::string bytes(std::initializer_list<unsigned> v) {
    std::string out;
    for (unsigned b : v)
        out.push_back(static_cast<char>(b));
    return out;
}

std::uint32_t u32(const std::string& s, std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i)
        v = v << 8 | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
    return v;
}
std::int32_t i32(const std::string& s, std::size_t at) {
    return static_cast<std::int32_t>(u32(s, at));
}

// A row along north at 10 m/s with all six 4 m sections open, five positions a second.
sprayd::history::PositionRow row(std::int64_t t_ms, double north_m, bool fix = true) {
    sprayd::history::PositionRow p;
    p.t_ms = t_ms;
    if (fix) {
        p.fix = 3;
        p.lat_deg = 52.0 + north_m / 111250.0;
        p.lon_deg = 5.0;
        p.track_deg = 0.0;
        p.speed_kmh = 36.0;
        p.alt_m = 12.5;
        p.hdop = 0.8;
        p.satellites = 12;
    }
    p.sections = 0x3F;
    p.target_rate_lha = 200.0;
    p.actual_rate_lha = 198.5;
    return p;
}
}  // namespace

TEST(IsoxmlBin, AKnownRecordIsTheseBytes) {
    x::TlgRecord rec;
    rec.time = {0x01020304u, 0x0506u};
    rec.position = {519800000, 56600000, 12345, 1, 8, 12};
    rec.values = {{0, 2000000}, {3, static_cast<std::int32_t>(0xFFFFF555u)}};
    std::string bin;
    x::append_record(bin, {true, true, true, true}, rec);
    EXPECT_EQ(bin, bytes({0x04, 0x03, 0x02, 0x01, 0x06, 0x05,  // ms of the day, days
                          0xC0, 0x84, 0xFB, 0x1E,              // north 51.98 deg
                          0xC0, 0xA5, 0x5F, 0x03,              // east 5.66 deg
                          0x39, 0x30, 0x00, 0x00,              // up 12.345 m
                          0x01, 0x08, 0x00, 0x0C,              // status, HDOP 0.8, 12
                          0x02,                                // two values
                          0x00, 0x80, 0x84, 0x1E, 0x00,        // #0: 2000000
                          0x03, 0x55, 0xF5, 0xFF, 0xFF}));     // #3: sections 1-6 on
    // Only the slots the header declares.
    std::string bare;
    x::append_record(bare, {false, false, false, false}, rec);
    EXPECT_EQ(bare.size(), 6u + 8u + 1u + 2u * 5u);
}

TEST(IsoxmlBin, TimeIsLocalMillisecondsAndDaysSince1980) {
    {
        const Zone z("XST-5:30");  // UTC+5:30
        // 2026-11-30T00:53:20.250Z = 06:23:20.250 there, day 17135 since 1980-01-01
        const x::LocalStamp s = x::local_stamp(1796000000250);
        EXPECT_EQ(s.days_since_1980, 17135);
        EXPECT_EQ(s.ms_of_day, 23000250u);
        // 2026-11-30T20:00:00.250Z is already 2026-12-01 01:30 there
        const x::LocalStamp n = x::local_stamp(1796068800250);
        EXPECT_EQ(n.days_since_1980, 17136);
        EXPECT_EQ(n.ms_of_day, 5400250u);
    }
    {
        const Zone z("YST+8");  // UTC-8: the day before
        const x::LocalStamp s = x::local_stamp(1796000000250);
        EXPECT_EQ(s.days_since_1980, 17134);
        EXPECT_EQ(s.ms_of_day, 60800250u);
    }
    const Zone z("UTC0");
    EXPECT_EQ(x::local_stamp(315532800000).days_since_1980, 0);  // 1980-01-01T00:00Z
    EXPECT_THROW(x::local_stamp(315532799000), std::runtime_error);
}

TEST(IsoxmlTaskData, AJobWithAGapInTheFix) {
    const Zone z("UTC0");
    r::JobData job;
    job.id = 7;
    job.record.name = "north & <south>";
    job.record.field = "Achterveld \"3\"";
    job.record.crop = "winter wheat";
    job.record.operator_name = "jan";
    job.record.products = {{"Capalo", 1.2, "l/ha"}, {"Sulphate", 2.5, "kg/ha"}, {"Mix", 3, "bags"}};
    job.started_ms = 1796000000000;
    job.stopped_ms = 1796000001600;
    job.area_ha = 0.0192;
    job.volume_l = 3.81;
    // 0.4 s on the row (two steps of 2 m), 0.8 s without fix, then two more steps.
    job.positions = {
        row(1796000000000, 0),        row(1796000000200, 2),        row(1796000000400, 4),
        row(1796000000600, 0, false), row(1796000000800, 0, false), row(1796000001000, 0, false),
        row(1796000001200, 10),       row(1796000001400, 12),       row(1796000001600, 14)};
    job.positions.back().sections = 0x01;  // the last one's sections sweep nothing
    const r::AsApplied map = r::as_applied(job);
    const r::TaskData files = r::isoxml_taskdata(job, map);
    ASSERT_EQ(files.records, job.positions.size());
    // Each record: 6 time, 8 north/east, 4 up, 1 status, 2 HDOP, 1 satellites, 1 count and the
    // values (5 bytes each): 7 with a fix, 6 without (no speed).
    const std::size_t with_fix = 6 + 8 + 4 + 1 + 2 + 1 + 1 + 7 * 5, gap = with_fix - 5;
    ASSERT_EQ(files.tlg_bin.size(), 6 * with_fix + 3 * gap);
    const std::string& b = files.tlg_bin;
    EXPECT_EQ(u32(b, 0), 3200000u);                   // 00:53:20 UTC
    EXPECT_EQ(i32(b, 6), 520000000);                  // north
    EXPECT_EQ(i32(b, 14), 12500);                     // up, mm
    EXPECT_EQ(static_cast<unsigned char>(b[18]), 1);  // GNSS fix
    // The values: rates in 0.01 mm^3/m^2, the condensed state, speed mm/s, the totals.
    const std::size_t v = 6 + 8 + 4 + 1 + 2 + 1;
    EXPECT_EQ(static_cast<unsigned char>(b[v]), 7);
    EXPECT_EQ(i32(b, v + 2), 2000000);       // 200 l/ha
    EXPECT_EQ(i32(b, v + 7), 1985000);       // 198.5 l/ha
    EXPECT_EQ(i32(b, v + 12), 1);            // working
    EXPECT_EQ(u32(b, v + 17), 0xFFFFF555u);  // sections 1-6 on, 7-16 not installed
    EXPECT_EQ(i32(b, v + 22), 10000);        // 10 m/s
    // The third record: two steps of 2 m by 24 m swept, at 198.5 l/ha.
    const std::size_t third = 2 * with_fix + v;
    EXPECT_NEAR(i32(b, third + 32), 96, 1);  // m^2
    EXPECT_EQ(i32(b, third + 27), 2);        // 96 m^2 x 198.5 l/ha = 1.9 L
    // The gap: no position is made up, the totals do not grow across it.
    const std::size_t g = 3 * with_fix;
    EXPECT_EQ(i32(b, g + 6), 0);
    EXPECT_EQ(i32(b, g + 10), 0);
    EXPECT_EQ(static_cast<unsigned char>(b[g + 18]), 0);  // no GPS fix
    EXPECT_EQ(static_cast<unsigned char>(b[g + v]), 6);
    const std::size_t after = 6 * with_fix + 3 * gap - with_fix + v;  // the last record
    EXPECT_NEAR(i32(b, after + 32), 192, 1);     // 96 + two more steps, none across the gap
    EXPECT_EQ(u32(b, after + 17), 0xFFFFF001u);  // section 1 (the lowest bits) alone

    const std::string& t = files.taskdata_xml;
    EXPECT_NE(t.find("B=\"north &amp; &lt;south&gt;\""), std::string::npos) << t;
    EXPECT_NE(t.find("C=\"Achterveld &quot;3&quot;\""), std::string::npos);
    EXPECT_NE(t.find("<PAN A=\"PDT1\" B=\"0001\" C=\"12000\""), std::string::npos);  // 1.2 l/ha
    EXPECT_NE(t.find("<PAN A=\"PDT2\" B=\"0006\" C=\"250\""), std::string::npos);    // 2.5 kg/ha
    EXPECT_NE(t.find("<PAN A=\"PDT3\" E=\"DET-2\""), std::string::npos);  // no DDI for bags
    EXPECT_NE(t.find("<TIM A=\"2026-11-30T00:53:20+00:00\" B=\"2026-11-30T00:53:21+00:00\""),
              std::string::npos);
    EXPECT_NE(t.find("<DLV A=\"0074\" B=\"192\" C=\"DET-1\"/>"), std::string::npos);
    EXPECT_NE(t.find("<DLV A=\"0050\" B=\"4\" C=\"DET-1\"/>"), std::string::npos);
    EXPECT_NE(t.find("<TLG A=\"TLG00001\" B=\"" + std::to_string(b.size()) + "\" C=\"1\"/>"),
              std::string::npos);
    EXPECT_NE(files.tlg_xml.find("<PTN A=\"\" B=\"\" C=\"\" D=\"\" F=\"\" G=\"\"/>"),
              std::string::npos)
        << files.tlg_xml;
}

TEST(IsoxmlTaskData, AltitudeOnlyWhereEveryFixHasOne) {
    r::JobData job;
    job.record.name = "2d";
    job.positions = {row(1796000000000, 0), row(1796000000200, 2), row(1796000000400, 0, false)};
    job.positions[1].alt_m.reset();  // a 2D fix
    const r::TaskData files = r::isoxml_taskdata(job, r::as_applied(job));
    EXPECT_NE(files.tlg_xml.find("<PTN A=\"\" B=\"\" D=\"\" F=\"\" G=\"\"/>"), std::string::npos)
        << files.tlg_xml;
    EXPECT_EQ(files.tlg_bin.size(),
              2 * (6 + 8 + 1 + 2 + 1 + 1 + 7 * 5) + (6 + 8 + 1 + 2 + 1 + 1 + 6 * 5));
}

TEST(IsoxmlTaskData, ABoomOf20SectionsHasTheirStatesIn161And162) {
    r::JobData job;
    job.record.name = "wide";
    job.boom.section_widths_m.assign(20, 1.5);
    job.positions = {row(1796000000000, 0), row(1796000000200, 2)};
    job.positions[0].sections = 0xFFFFF;           // all 20 open
    job.positions[1].sections = 0x80001 | 1u << 16;  // 1, 17 and 20
    const r::TaskData files = r::isoxml_taskdata(job, r::as_applied(job));
    // The header: DDI 162 for sections 17-32 after the seven others, on the boom.
    EXPECT_NE(files.tlg_xml.find("<DLV A=\"00A2\" B=\"\" C=\"DET-2\"/>"), std::string::npos)
        << files.tlg_xml;
    const std::string& t = files.taskdata_xml;
    EXPECT_NE(t.find("B=\"00A1\" C=\"1\" D=\"8\" E=\"sections 1-16\""), std::string::npos) << t;
    EXPECT_NE(t.find("B=\"00A2\" C=\"1\" D=\"8\" E=\"sections 17-32\""), std::string::npos) << t;
    for (int s = 1; s <= 20; ++s)  // a DET of type section for every section
        EXPECT_NE(t.find("<DET A=\"DET-" + std::to_string(3 + s) + "\" B=\"" +
                         std::to_string(3 + s) + "\" C=\"4\" D=\"section " + std::to_string(s) +
                         "\""),
                  std::string::npos)
            << s;
    // Each record: 8 values of 5 bytes; #3 is DDI 161, #7 DDI 162.
    const std::size_t record = 6 + 8 + 4 + 1 + 2 + 1 + 1 + 8 * 5;
    ASSERT_EQ(files.tlg_bin.size(), 2 * record);
    const std::string& b = files.tlg_bin;
    const std::size_t v = 6 + 8 + 4 + 1 + 2 + 1;
    EXPECT_EQ(static_cast<unsigned char>(b[v]), 8);
    EXPECT_EQ(static_cast<unsigned char>(b[v + 16]), 3);
    EXPECT_EQ(u32(b, v + 17), 0x55555555u);  // sections 1-16 on
    EXPECT_EQ(static_cast<unsigned char>(b[v + 36]), 7);
    EXPECT_EQ(u32(b, v + 37), 0xFFFFFF55u);  // 17-20 on, 21-32 not installed
    EXPECT_EQ(u32(b, record + v + 17), 0x00000001u);  // section 1 alone of 1-16
    EXPECT_EQ(u32(b, record + v + 37), 0xFFFFFF41u);  // 17 and 20 of 17-32
}

TEST(IsoxmlTaskData, TheWaterIsAProductAndTheNoteAComment) {
    r::JobData job;
    job.record.name = "j";
    job.record.products = {{"Capalo", 1.2, "l/ha"}};
    job.record.water_lha = 200.0;
    job.record.note = "wind 2 m/s from the west, dry \xC3\xA9t\xC3\xA9 and more after it";
    job.started_ms = 1796000000000;
    job.positions = {row(1796000000000, 0), row(1796000000200, 2)};
    const std::string t = r::isoxml_taskdata(job, r::as_applied(job)).taskdata_xml;
    EXPECT_NE(t.find("<PDT A=\"PDT2\" B=\"water\"/>"), std::string::npos) << t;
    EXPECT_NE(t.find("<PAN A=\"PDT2\" B=\"0001\" C=\"2000000\" E=\"DET-2\""), std::string::npos);
    // A comment's free text holds 32 characters (ISO 11783-10): here 33 bytes, no character cut.
    EXPECT_NE(t.find("<CAN C=\"wind 2 m/s from the west, dry \xC3\xA9t\"/>"), std::string::npos)
        << t;
    job.record.water_lha.reset();
    job.record.note = "";
    const std::string bare = r::isoxml_taskdata(job, r::as_applied(job)).taskdata_xml;
    EXPECT_EQ(bare.find("water"), std::string::npos);
    EXPECT_EQ(bare.find("<CAN"), std::string::npos);
}

TEST(IsoxmlZip, HoldsTheTaskDataFolder) {
    const std::string dir = temp_dir();
    r::JobData job;
    job.record.name = "j";
    job.started_ms = 1796000000000;
    job.positions = {row(1796000000000, 0), row(1796000000200, 2)};
    const std::string path = dir + "/task.zip";
    r::write_isoxml(job, r::as_applied(job), path);
    int err = 0;
    zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
    ASSERT_NE(z, nullptr);
    for (const char* name :
         {"TASKDATA/TASKDATA.XML", "TASKDATA/TLG00001.XML", "TASKDATA/TLG00001.BIN"}) {
        zip_stat_t st;
        EXPECT_EQ(zip_stat(z, name, 0, &st), 0) << name;
    }
    zip_stat_t st;
    ASSERT_EQ(zip_stat(z, "TASKDATA/TLG00001.BIN", 0, &st), 0);
    EXPECT_EQ(st.size, r::isoxml_taskdata(job, r::as_applied(job)).tlg_bin.size());
    zip_close(z);
    // A folder that is not there: the message names the file.
    try {
        r::write_isoxml(job, r::as_applied(job), dir + "/no/such/task.zip");
        ADD_FAILURE() << "wrote into a folder that does not exist";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(dir + "/no/such/task.zip"), std::string::npos)
            << e.what();
    }
    std::filesystem::remove_all(dir);
}
