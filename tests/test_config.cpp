// The TOML reader: every problem is named with its key, its value and what is allowed.
#include <gtest/gtest.h>

#include <cmath>

#include "config/settings.hpp"
#include "config/toml_reader.hpp"

using namespace sprayd;

namespace {
std::vector<config::Problem> read(std::string_view text, model::PlantParams& p) {
    auto doc = config::parse_text(text);
    std::vector<config::Problem> problems;
    config::TableReader plant(doc["plant"].as_table(), "plant", problems);
    model::read_plant_params(plant, p);
    return problems;
}
}  // namespace

TEST(Config, OutOfRangeNamesKeyValueAndRange) {
    model::PlantParams p;
    auto problems = read("[plant.motor]\nresistance_ohm = -3\n", p);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].key, "plant.motor.resistance_ohm");
    EXPECT_NE(problems[0].message.find("is -3"), std::string::npos);
    EXPECT_NE(problems[0].message.find("between 0.1 and 1000 ohm"), std::string::npos);
    EXPECT_DOUBLE_EQ(p.motor.resistance_ohm, 10.0);  // the default is kept
}

TEST(Config, UnknownKeyIsReported) {
    model::PlantParams p;
    auto problems = read("[plant.motor]\nresistence_ohm = 3\n", p);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].key, "plant.motor.resistence_ohm");
    EXPECT_NE(problems[0].message.find("not a known key"), std::string::npos);
    EXPECT_NE(problems[0].message.find("resistance_ohm"), std::string::npos);
}

TEST(Config, WrongTypeAndAllProblemsAtOnce) {
    model::PlantParams p;
    auto problems = read("[plant.duct]\norder = 2.5\n[plant.nozzle]\ncount = \"many\"\n", p);
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0].key, "plant.duct.order");
    EXPECT_NE(problems[0].message.find("whole number from 1 to 8"), std::string::npos);
    EXPECT_EQ(problems[1].key, "plant.nozzle.count");
}

TEST(Config, CrossKeyRule) {
    model::PlantParams p;
    auto problems = read("[plant.motor]\ncoulomb_nm = 0.3\nstiction_nm = 0.2\n", p);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].key, "plant.motor.stiction_nm");
    EXPECT_NE(problems[0].message.find("F_c <= F_s"), std::string::npos);
}

TEST(Config, IntegersAreAcceptedForNumbers) {
    model::PlantParams p;
    auto problems = read("[plant.motor]\nresistance_ohm = 12\n", p);
    EXPECT_TRUE(problems.empty());
    EXPECT_DOUBLE_EQ(p.motor.resistance_ohm, 12.0);
}

TEST(Config, SyntaxErrorGivesLine) {
    try {
        config::parse_text("[plant\nx = 1\n", "bad.toml");
        FAIL() << "no error";
    } catch (const config::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.toml:1:"), std::string::npos) << e.what();
    }
}

TEST(Config, ControllerChoiceIsChecked) {
    auto doc = config::parse_text(
        "[controller]\nname = \"pid9000\"\n[controller.paper-smc]\nsign_zero = \"maybe\"\n");
    std::vector<config::Problem> problems;
    config::TableReader root(&doc, "", problems);
    config::ModelSettings s;
    config::read_model_settings(root, s);
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_EQ(problems[0].key, "controller.name");
    EXPECT_NE(problems[0].message.find("\"sprayd\", \"paper-smc\""), std::string::npos);
    EXPECT_EQ(problems[1].key, "controller.paper-smc.sign_zero");
    EXPECT_NE(problems[1].message.find("\"zero\", \"plus\", \"minus\""), std::string::npos);
}

TEST(Config, ShippedConfigIsValidAndMatchesTheBuiltInDefaults) {
    // etc/sprayd.toml writes every model key out; it must parse cleanly and say the same as the
    // defaults in code, so the two cannot drift apart.
    const auto s = config::load_model_settings(SPRAYD_SOURCE_DIR "/etc/sprayd.toml");
    const model::PlantParams d;
    EXPECT_DOUBLE_EQ(s.plant.motor.viscous_nm_s_per_rad, d.motor.viscous_nm_s_per_rad);
    EXPECT_DOUBLE_EQ(s.plant.motor.inductance_h, d.motor.inductance_h);
    EXPECT_DOUBLE_EQ(s.plant.motor.inertia_kg_m2, d.motor.inertia_kg_m2);
    EXPECT_DOUBLE_EQ(s.plant.motor.coulomb_nm, d.motor.coulomb_nm);
    EXPECT_DOUBLE_EQ(s.plant.valve.return_slope, d.valve.return_slope);
    EXPECT_DOUBLE_EQ(s.plant.valve.return_offset, d.valve.return_offset);
    EXPECT_DOUBLE_EQ(s.plant.valve.delay_closing_s, d.valve.delay_closing_s);
    EXPECT_DOUBLE_EQ(s.plant.valve.delay_opening_s, d.valve.delay_opening_s);
    EXPECT_DOUBLE_EQ(s.plant.pump.mean_flow_lpm, d.pump.mean_flow_lpm);
    EXPECT_DOUBLE_EQ(s.plant.pump.speed_rpm, d.pump.speed_rpm);
    EXPECT_DOUBLE_EQ(s.plant.accumulator.gas_volume_l, d.accumulator.gas_volume_l);
    EXPECT_EQ(s.plant.duct.order, d.duct.order);
    EXPECT_DOUBLE_EQ(s.plant.duct.natural_hz, d.duct.natural_hz);
    EXPECT_EQ(s.plant.nozzle.count, d.nozzle.count);
    EXPECT_DOUBLE_EQ(s.plant.sensor.noise_bar, d.sensor.noise_bar);
    const control::PaperSmcParams pd;
    // E is the one deliberate difference: the paper's 7 is unstable for the 0.23 s delay.
    EXPECT_DOUBLE_EQ(pd.E, 7.0);
    EXPECT_NEAR(s.controllers.paper_smc.E, 1.0 / (std::exp(1.0) * 0.23), 0.01);
    EXPECT_DOUBLE_EQ(s.controllers.paper_smc.a, pd.a);
    EXPECT_DOUBLE_EQ(s.controllers.paper_smc.hhat_s, pd.hhat_s);
    EXPECT_DOUBLE_EQ(s.controllers.paper_smc.design.alpha, pd.design.alpha);
    const control::SpraydParams sd;
    EXPECT_DOUBLE_EQ(s.controllers.sprayd.hydraulic_lag_s, sd.hydraulic_lag_s);
    EXPECT_NEAR(s.controllers.sprayd.window_s, sd.window_s, 1e-6);
    EXPECT_DOUBLE_EQ(s.controllers.sprayd.kp_v_per_deg, sd.kp_v_per_deg);
    EXPECT_DOUBLE_EQ(s.controllers.sprayd.tolerance_pct, sd.tolerance_pct);
    EXPECT_DOUBLE_EQ(s.controllers.sprayd.bias_rate_rest, sd.bias_rate_rest);
    EXPECT_EQ(s.controller, "sprayd");
}
