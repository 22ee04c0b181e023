// A confirmed calibration while sprayd runs (docs/CALIBRATE.md): the loop takes the controllers
// built on the new design over only with the mode off, keeps the operator's gains, and gives the
// old ones back to be freed off the loop.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "control/paper_smc.hpp"
#include "control/registry.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;
using namespace sprayd::daemon;

namespace {

std::vector<std::unique_ptr<control::Controller>> controllers_on(double km_deg_per_vs) {
    control::ControllerSettings s;
    s.paper_smc.design.km_deg_per_vs = km_deg_per_vs;
    std::vector<std::unique_ptr<control::Controller>> cs;
    for (auto n : control::controller_names())
        cs.push_back(control::make_controller(n, s, 0.001));
    return cs;
}

// The set on a design with this K_m, offered for the whole boom of the rig (6 x 8 nozzles).
std::uint64_t offer_on(RtLoop& rt, double km_deg_per_vs) {
    model::ReducedParams design;
    design.km_deg_per_vs = km_deg_per_vs;
    return rt.offer_controllers(controllers_on(km_deg_per_vs), design, 48);
}

const control::PaperSmc* paper_smc(const RtLoop& rt) {
    for (const auto& c : rt.controllers())
        if (c->name() == "paper-smc") return dynamic_cast<const control::PaperSmc*>(c.get());
    return nullptr;
}

struct Rig {
    Rig()
        : io(scenario(), 6, 8, 2.0),
          sup(control::SafetyParams{}, control::RegulationParams{}, rate::NozzleRating{}) {
        RtOptions o;
        o.realtime = false;
        rt = std::make_unique<RtLoop>(o, io, sup, controllers_on(1.71), 0);
    }
    static sim::Scenario scenario() {
        sim::Scenario sc;
        sc.speed = {{0.0, 8.0}};
        return sc;
    }
    void mode(control::Mode m) {
        rt->push_command({RtCommand::Kind::set_mode, static_cast<std::uint32_t>(m), 0, 0, 0});
    }
    SimPlantIo io;
    control::Supervisor sup;
    std::unique_ptr<RtLoop> rt;
};

}  // namespace

TEST(CalibrateLive, TheLoopTakesANewDesignOnlyWithTheModeOff) {
    Rig r;
    r.rt->push_command({RtCommand::Kind::set_sections, 0x3F, 0, 0, 0});
    r.mode(control::Mode::pressure);
    for (int k = 0; k < 100; ++k)
        r.rt->step_once();
    const control::Controller* before = r.rt->controllers().front().get();
    r.sup.set_design(model::ReducedParams{}, 48);
    const double open_speed_before = r.sup.switch_open_speed();
    const std::uint64_t offer = offer_on(*r.rt, 2.5);
    EXPECT_GT(offer, 0u);
    for (int k = 0; k < 200; ++k)
        r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), 0u) << "taken while regulating";
    EXPECT_DOUBLE_EQ(r.sup.switch_open_speed(), open_speed_before);
    EXPECT_EQ(r.rt->controllers().front().get(), before);
    EXPECT_DOUBLE_EQ(paper_smc(*r.rt)->params().design.km_deg_per_vs, 1.71);
    // The operator's gains, given after the set was built, reach the new set too.
    r.rt->push_command({RtCommand::Kind::set_gains, 0, 3.0, 8.0, 0.05});
    r.mode(control::Mode::off);
    r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), offer);
    ASSERT_NE(paper_smc(*r.rt), nullptr);
    EXPECT_DOUBLE_EQ(paper_smc(*r.rt)->params().design.km_deg_per_vs, 2.5);
    EXPECT_DOUBLE_EQ(paper_smc(*r.rt)->params().E, 3.0);
    EXPECT_DOUBLE_EQ(paper_smc(*r.rt)->params().hhat_s, 0.05);
    // The boom switching's opening speed starts from the new design too (no closure shown yet):
    // a faster valve opens the boom sooner.
    EXPECT_FALSE(r.sup.switch_speed_learnt());
    EXPECT_GT(r.sup.switch_open_speed(), open_speed_before * 1.2);
    // The next regulation runs on the new set: the old one (not freed yet) is left as it was.
    const control::ControllerTelemetry old_before = before->telemetry();
    r.mode(control::Mode::pressure);
    r.rt->push_command({RtCommand::Kind::set_pressure, 0, 3.0, 0, 0});
    bool regulated = false;
    for (int k = 0; k < 300; ++k) {
        r.rt->step_once();
        r.rt->drain_samples([&](const RtSample& s) { regulated = regulated || s.regulating; });
    }
    EXPECT_TRUE(regulated);
    EXPECT_NE(r.rt->controllers().front()->telemetry().valve_deg_target,
              old_before.valve_deg_target);
    EXPECT_EQ(before->telemetry().valve_deg_target, old_before.valve_deg_target);
    EXPECT_EQ(before->telemetry().valve_deg_est, old_before.valve_deg_est);
    r.rt->free_retired_controllers();  // the old set, freed off the loop (ASan checks it)
}

TEST(CalibrateLive, ALaterOfferReplacesOneNotTakenYet) {
    Rig r;
    r.mode(control::Mode::manual);
    r.rt->step_once();
    offer_on(*r.rt, 2.0);
    const std::uint64_t second = offer_on(*r.rt, 3.0);
    r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), 0u);
    r.mode(control::Mode::off);
    r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), second);
    EXPECT_DOUBLE_EQ(paper_smc(*r.rt)->params().design.km_deg_per_vs, 3.0);
    // The old set waits to be freed: a further offer is taken only once it is.
    const std::uint64_t third = offer_on(*r.rt, 1.0);
    r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), second);
    r.rt->free_retired_controllers();
    r.rt->step_once();
    EXPECT_EQ(r.rt->controllers_taken(), third);
    r.rt->free_retired_controllers();
}
