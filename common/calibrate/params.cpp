#include "calibrate/params.hpp"

namespace sprayd::calibrate {

void read_calibrate_params(config::TableReader& t, CalibrateParams& p) {
    t.number("min_bar", p.min_bar, 0.2, 10.0, "bar");
    t.number("max_bar", p.max_bar, 0.5, 10.0, "bar");
    t.number("margin_bar", p.margin_bar, 0.05, 1.0, "bar");
    t.number("max_s", p.max_s, 30.0, 600.0, "s");
    t.number("voltage_max_v", p.voltage_max_v, 1.0, 48.0, "V");
    t.number("ripple_s", p.ripple_s, 0.5, 10.0, "s");
    t.integer("probes", p.probes, 3, 14);
    t.number("probe_s", p.probe_s, 0.01, 0.5, "s");
    t.number("probe_hold_s", p.probe_hold_s, 0.2, 5.0, "s");
    t.number("step_bar", p.step_bar, 0.1, 2.0, "bar");
    t.number("pulse_hold_s", p.pulse_hold_s, 0.5, 5.0, "s");
    t.integer("map_points", p.map_points, 0, 20);
    t.boolean("open_stop", p.open_stop);
    t.number("open_stop_s", p.open_stop_s, 1.0, 60.0, "s");
    t.number("open_stop_deg", p.open_stop_deg, -90.0, 90.0, "deg");
    if (p.max_bar < p.min_bar + 1.0)
        t.problem("max_bar", "is " + config::format_number(p.max_bar) +
                                 "; must be at least 1 bar above min_bar (" +
                                 config::format_number(p.min_bar) +
                                 "): the sequence needs room for its steps");
    t.finish();
}

}  // namespace sprayd::calibrate
