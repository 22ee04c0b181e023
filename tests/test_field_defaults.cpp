// The defaults file an installed sprayd ships (/usr/share/sprayd/sprayd.toml, this repository's
// etc/sprayd.toml) lists every key with the value sprayd takes when the site's file leaves it
// out: the built-in default. A key whose default changes in the code and not in the file (or
// the other way round) is named here.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <string>

#include "config/read_recorder.hpp"
#include "config/toml_reader.hpp"
#include "daemon_config.hpp"

using namespace sprayd;

namespace {
// Every leaf key of a TOML table, dotted.
void leaf_keys(const toml::table& t, const std::string& prefix, std::set<std::string>& out) {
    for (const auto& [k, v] : t) {
        const std::string key =
            prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = v.as_table())
            leaf_keys(*sub, key, out);
        else
            out.insert(key);
    }
}
// The same value: text exactly; numbers to the 6 significant digits the file writes derived
// values with (1/23 s as 0.0434783).
bool same_value(const std::string& a, const std::string& b) {
    if (a == b) return true;
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
    if (a.empty() || b.empty() || *end_a != '\0' || *end_b != '\0') return false;
    return std::fabs(x - y) <= 1e-6 * std::max(std::fabs(x), std::fabs(y));
}
}  // namespace

TEST(ShippedDefaults, EveryKeyOfTheDefaultsFileIsTheBuiltInDefault) {
    const std::string file = SPRAYD_SOURCE_DIR "/etc/sprayd.toml";
    config::ReadRecorder rec;
    (void)daemon::load_daemon_config(file);
    std::map<std::string, const config::KeyRead*> read;
    for (const auto& r : rec.reads()) {
        read[r.key] = &r;
        EXPECT_TRUE(same_value(r.after, r.before))
            << file << ": " << r.key << " = " << r.after << ", but sprayd's built-in default is "
            << r.before << "; change one of them";
    }
    std::set<std::string> keys;
    leaf_keys(config::parse_file(file), "", keys);
    EXPECT_GT(keys.size(), 100u);
    for (const auto& k : keys)
        EXPECT_TRUE(read.count(k)) << k << " is in " << file
                                   << " but was not compared with a built-in default";
}

TEST(ShippedDefaults, TheRecorderSeesAValueThatDiffersFromItsDefault) {
    config::ReadRecorder rec;
    (void)daemon::parse_daemon_config("[regulation]\nmax_bar = 4.5\n", "<test>");
    ASSERT_EQ(rec.reads().size(), 1u);
    EXPECT_EQ(rec.reads()[0].key, "regulation.max_bar");
    EXPECT_EQ(rec.reads()[0].after, "4.5");
    EXPECT_FALSE(same_value(rec.reads()[0].before, rec.reads()[0].after));
    EXPECT_TRUE(same_value("0.043478299999999998", "0.043478260869565216"));
    EXPECT_FALSE(same_value("0.0435", "0.043478260869565216"));
    EXPECT_FALSE(same_value("\"can\"", "\"sim\""));
}

TEST(ShippedDefaults, ASiteThatOnlyNamesPaperSmcGetsTheStableDefaultGain) {
    // The installed conffile leaves [controller.paper-smc] out: E is the built-in default.
    const daemon::DaemonConfig c =
        daemon::parse_daemon_config("[controller]\nname = \"paper-smc\"\n", "<site>");
    EXPECT_DOUBLE_EQ(c.model.controllers.paper_smc.E, 1.6);
    EXPECT_LT(c.model.controllers.paper_smc.E, daemon::gain_bound(c).e_max);
}
