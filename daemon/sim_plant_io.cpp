#include "sim_plant_io.hpp"

#include <algorithm>
#include <bit>

namespace sprayd::daemon {

using sim::FaultKind;

SimPlantIo::SimPlantIo(const sim::Scenario& scenario, int sections, int nozzles_per_section,
                       double initial_bar, double closed_max_bar)
    : scenario_(scenario),
      model_(scenario.plant),
      sections_(sections),
      per_section_(nozzles_per_section) {
    // Start at rest: sections closed (the daemon starts in off), the valve where the boom would
    // read `initial_bar` with every section open, or open enough for the closed boom to stay
    // at `closed_max_bar` (a restored 3.5 bar set-point's angle dead-heads it at 7 bar).
    model_.set_nozzles_open(nozzles_total());
    const double open_deg = model_.steady_angle_deg(initial_bar * 1e5);
    model_.set_nozzles_open(0);
    model_.reset_steady(std::min(open_deg, model_.steady_angle_deg(closed_max_bar * 1e5)));
    last_pa_ = model_.measured_pressure_pa();
}

int SimPlantIo::nozzles_for(std::uint32_t sections) const {
    const std::uint32_t valid = sections_ >= 32 ? ~0u : ((1u << sections_) - 1u);
    return std::popcount(sections & valid) * per_section_;
}

PlantStatus SimPlantIo::read(double t_s, PlantReading& r) {
    const auto& sc = scenario_;
    double p = model_.measured_pressure_pa();
    r.pressure_fresh = true;
    if (sc.fault_active(FaultKind::pressure_stuck, t_s)) {
        if (!was_stuck_) stuck_pa_ = p;
        was_stuck_ = true;
        p = stuck_pa_;
    } else {
        was_stuck_ = false;
    }
    if (sc.fault_active(FaultKind::pressure_open, t_s)) p = -1.25e5;  // 4-20 mA loop at 0 mA
    if (sc.fault_active(FaultKind::pressure_short, t_s)) p = 15.0e5;  // ... at its rail
    if (sc.fault_active(FaultKind::pressure_lost, t_s)) r.pressure_fresh = false;
    // A transducer that stops sending leaves its last value, as on CAN.
    if (r.pressure_fresh) last_pa_ = p;
    r.pressure_pa = last_pa_;
    r.speed_kmh = sc.speed_kmh(t_s);
    r.speed_valid = !sc.speed.empty() && !sc.fault_active(FaultKind::speed_lost, t_s);
    r.section_request = false;
    const double lt = sc.local_time(t_s);
    if (sc.loop && next_switch_ > 0 && next_switch_ <= sc.sections.size() &&
        lt < sc.sections[next_switch_ - 1].t_s)
        next_switch_ = 0;  // the scenario started again
    while (next_switch_ < sc.sections.size() && sc.sections[next_switch_].t_s <= lt) {
        r.section_request = true;
        r.sections = sc.sections[next_switch_].mask;
        ++next_switch_;
    }
    // Stall once per fault window (the loop sleeps through it).
    r.stall_s = 0.0;
    if (sc.fault_active(FaultKind::rt_stall, t_s) && t_s > stall_done_until_) {
        for (const auto& f : sc.faults)
            if (f.kind == FaultKind::rt_stall && lt >= f.t_s && lt < f.t_s + f.duration_s)
                r.stall_s = f.t_s + f.duration_s - lt;
        stall_done_until_ = t_s + r.stall_s;
    }
    return {};
}

PlantStatus SimPlantIo::write(double t_s, double dt_s, double voltage_v, std::uint32_t sections) {
    int open = nozzles_for(sections);
    if (scenario_.fault_active(FaultKind::nozzles_blocked, t_s)) open = 0;
    if (open != model_.nozzles_open()) model_.set_nozzles_open(open);
    // After a long stall the plant has moved on by the whole gap; cap the work of one call.
    model_.step(voltage_v, std::min(dt_s, 1.0));
    return {};
}

}  // namespace sprayd::daemon
