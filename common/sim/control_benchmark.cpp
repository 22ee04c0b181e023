#include "sim/control_benchmark.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "rate/rate.hpp"
#include "sim/scenario.hpp"

namespace sprayd::sim {

namespace {

constexpr double kDt = 0.001;
constexpr double kPa = 1e5;
constexpr int kSections = 6;  // the plant's nozzles in 6 equal sections (48: 8 each)
constexpr std::uint32_t kAllSections = (1u << kSections) - 1u;
constexpr double kBand = 0.02;         // settled: within +-2 % ...
constexpr double kWindowS = 0.05;      // ... on a 50 ms mean
constexpr double kSteadyAfterS = 2.0;  // steady state: 2 s after the last event
constexpr double kErrorWindowS = 0.5;  // the steady-state error: the last 0.5 s of a hold
constexpr double kRateTarget = 200.0;  // L/ha in the field run

// What the scenario does over time.
struct Drive {
    control::Mode mode = control::Mode::pressure;
    double duration_s = 10.0;
    double initial_bar = 2.0;  // the plant starts at rest where all nozzles read this
    std::vector<std::pair<double, double>> setpoints;  // (t, bar), pressure mode, in time order
    Scenario course;  // speed and sections over time (rate mode, section switching)
    std::uint32_t initial_sections = kAllSections;
    double rate_lha = kRateTarget;  // rate mode's target
};

// The recorded run, every period.
struct Record {
    std::vector<double> t, sp, p, p_true, u, speed, valve;
    std::vector<int> nozzles;
    std::vector<char> regulating;
    rate::NozzleRating rating;  // the plant's nozzles, as the supervisor rates them
    double rate_lha = kRateTarget;
};

Drive step_drive(bool quick) {
    Drive d;
    const double hold = quick ? 3.0 : 5.0;
    d.initial_bar = 2.0;
    d.setpoints = {{0.0, 2.0}, {1.0, 3.0}, {1.0 + hold, 2.0}};
    d.duration_s = 1.0 + 2.0 * hold;
    return d;
}

Drive sections_drive(bool quick) {
    // A 6-section boom at 3 bar: the outer sections at an overlap, a narrow strip, a wedge.
    Drive d;
    d.initial_bar = 3.0;
    d.setpoints = {{0.0, 3.0}};
    const double hold = 3.0;
    const std::vector<std::uint32_t> patterns =
        quick ? std::vector<std::uint32_t>{0b011110, kAllSections, 0b000011, kAllSections}
              : std::vector<std::uint32_t>{0b011110, kAllSections, 0b001100, kAllSections,
                                           0b111110, 0b111100,     0b111000, kAllSections,
                                           0b010101, kAllSections};
    double t = 1.0;
    for (auto m : patterns) {
        d.course.sections.push_back({t, m});
        t += hold;
    }
    d.duration_s = t;
    return d;
}

Drive field_drive(bool quick) {
    // Rate mode at 200 L/ha: pull away with the boom closed, open at 8 km/h, up to 12 km/h,
    // a slow-down to 7 km/h for a wet patch, the outer sections closing at an overlap, a
    // headland turn at 6 km/h with the boom closed, back up to 10 km/h and a wedge-shaped end.
    Drive d;
    d.mode = control::Mode::rate;
    d.initial_bar = 2.0;
    d.initial_sections = 0;
    auto& c = d.course;
    if (quick) {
        c.speed = {{0, 0}, {4, 8}, {8, 8}, {11, 12}, {20, 12}};
        c.sections = {{5, kAllSections}, {14, 0b011110}, {17, kAllSections}};
        d.duration_s = 20.0;
        return d;
    }
    c.speed = {{0, 0},   {5, 8},   {8, 8},  {12, 12}, {25, 12}, {28, 7}, {33, 7},
               {36, 12}, {50, 12}, {53, 6}, {65, 6},  {69, 10}, {90, 10}};
    c.sections = {{6, kAllSections},  {18, 0b011110}, {22, kAllSections}, {41, 0b001100},
                  {44, kAllSections}, {54, 0},        {62, kAllSections}, {74, 0b111110},
                  {77, 0b111100},     {80, 0b111000}, {83, 0b110000},     {86, kAllSections}};
    d.duration_s = 90.0;
    return d;
}

// Open nozzles with the sections of `mask` open, on a boom of `total` nozzles.
int nozzles_for(std::uint32_t mask, int total) {
    return static_cast<int>(
        std::lround(std::popcount(mask & kAllSections) * static_cast<double>(total) / kSections));
}

double setpoint_at(const Drive& d, double t) {
    double bar = d.setpoints.empty() ? d.initial_bar : d.setpoints.front().second;
    for (const auto& [ts, b] : d.setpoints)
        if (t >= ts) bar = b;
    return bar;
}

// Runs the drive through the supervisor, as the daemon's loop does: read, supervise (which
// updates the controller), switch the sections, hold the voltage for one period.
Record run_drive(const Drive& d, std::string_view controller, const model::PlantParams& params,
                 const control::ControllerSettings& settings) {
    model::EvaluationModel plant(params);
    const int total = params.nozzle.count;
    plant.set_nozzles_open(nozzles_for(kAllSections, total));
    const double start_deg = plant.steady_angle_deg(d.initial_bar * kPa);
    plant.set_nozzles_open(nozzles_for(d.initial_sections, total));
    plant.reset_steady(start_deg);

    control::ControllerSettings s = settings;
    s.oracle_plant = &plant;
    auto ctl = control::make_controller(controller, s, kDt);

    rate::NozzleRating rating;
    rating.flow_lpm = params.nozzle.flow_lpm;
    rating.pressure_bar = params.nozzle.pressure_bar;
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, rating);
    sup.set_controller(ctl.get());
    sup.set_rate(d.rate_lha);
    sup.set_pressure_setpoint(setpoint_at(d, 0.0));
    sup.set_sections(d.initial_sections);
    sup.set_mode(d.mode);

    Record r;
    r.rating = rating;
    r.rate_lha = d.rate_lha;
    const auto steps = static_cast<std::size_t>(std::llround(d.duration_s / kDt));
    for (auto* v : {&r.t, &r.sp, &r.p, &r.p_true, &r.u, &r.speed, &r.valve})
        v->reserve(steps);
    std::size_t next_switch = 0;
    for (std::size_t k = 0; k < steps; ++k) {
        const double t = static_cast<double>(k) * kDt;
        while (next_switch < d.course.sections.size() && d.course.sections[next_switch].t_s <= t)
            sup.set_sections(d.course.sections[next_switch++].mask);
        sup.set_pressure_setpoint(setpoint_at(d, t));
        const double speed = d.course.speed_kmh(t);

        control::SupervisorInput in;
        in.t_s = t;
        in.dt_s = kDt;
        in.pressure_pa = plant.measured_pressure_pa();
        in.speed_kmh = speed;
        in.speed_valid = d.mode == control::Mode::rate;
        in.nozzles_total = plant.nozzles_total();
        in.nozzles_for_sections = nozzles_for(sup.sections(), total);
        const control::SupervisorOutput out = sup.step(in);
        plant.set_nozzles_open(nozzles_for(out.sections, total));

        r.t.push_back(t);
        r.sp.push_back(out.setpoint_pa);
        r.p.push_back(in.pressure_pa);
        r.p_true.push_back(plant.sensor_pressure_true_pa());
        r.u.push_back(out.voltage_v);
        r.speed.push_back(speed);
        r.valve.push_back(plant.valve_deg());
        r.nozzles.push_back(plant.nozzles_open());
        r.regulating.push_back(out.regulating ? 1 : 0);
        plant.step(out.voltage_v, kDt);
    }
    return r;
}

std::vector<double> moving_mean(const std::vector<double>& v, std::size_t n) {
    std::vector<double> out(v.size());
    double sum = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
        sum += v[i];
        if (i >= n) sum -= v[i - n];
        out[i] = sum / static_cast<double>(std::min(i + 1, n));
    }
    return out;
}

struct Event {
    std::size_t begin, end;  // the hold: [begin, end)
    bool setpoint_step;      // else a section switch
    double from_pa, to_pa;
};

// Set-point steps and section switches that leave the boom spraying; each holds until the next
// change of either. Ramps of the set-point (rate mode follows the speed) are not steps.
std::vector<Event> find_events(const Record& r) {
    std::vector<std::size_t> changes;
    std::vector<Event> ev;
    for (std::size_t k = 1; k < r.t.size(); ++k) {
        const bool nozzles = r.nozzles[k] != r.nozzles[k - 1];
        const bool step = r.regulating[k] && r.regulating[k - 1] &&
                          std::abs(r.sp[k] - r.sp[k - 1]) > 0.005 * std::abs(r.sp[k - 1]);
        if (nozzles || step) {
            changes.push_back(k);
            if (r.nozzles[k] > 0)
                ev.push_back({k, 0, step && !nozzles, step ? r.sp[k - 1] : r.sp[k], r.sp[k]});
        }
    }
    for (auto& e : ev) {
        e.end = r.t.size();
        for (auto c : changes)
            if (c > e.begin) {
                e.end = c;
                break;
            }
    }
    return ev;
}

struct EventFigures {
    std::optional<double> settle_s;
    std::optional<double> reaction_s;
    double overshoot_pct = 0.0;
    std::optional<double> error_pct;
};

// `stay_s`: how long the mean must stay inside to count as settled; 0: until the hold ends.
EventFigures measure(const Record& r, const std::vector<double>& mm, const Event& e,
                     double stay_s) {
    EventFigures f;
    const double t0 = r.t[e.begin];
    // next_out[k]: the first sample from k on that is outside the band (or the hold's end).
    std::vector<std::size_t> next_out(e.end - e.begin + 1, e.end);
    for (std::size_t k = e.end; k-- > e.begin;) {
        const bool inside = r.regulating[k] && std::abs(mm[k] - r.sp[k]) <= kBand * r.sp[k];
        next_out[k - e.begin] = inside ? next_out[k + 1 - e.begin] : k;
    }
    const auto stay = static_cast<std::size_t>(std::lround(stay_s / kDt));
    // It must be seen inside for at least a window: a hold that ends on the way in is not settled.
    const auto least = static_cast<std::size_t>(std::lround(kWindowS / kDt));
    for (std::size_t k = e.begin; k < e.end; ++k) {
        const std::size_t until = stay > 0 ? std::min(e.end, k + stay) : e.end;
        if (next_out[k - e.begin] > k && next_out[k - e.begin] >= until && until - k >= least) {
            f.settle_s = r.t[k] - t0;
            break;
        }
    }
    if (e.setpoint_step) {
        const double dir = e.to_pa >= e.from_pa ? 1.0 : -1.0;
        const double step = std::abs(e.to_pa - e.from_pa);
        double worst = 0.0;
        for (std::size_t k = e.begin; k < e.end; ++k) {
            if (!f.reaction_s && dir * (mm[k] - e.from_pa) >= 0.1 * step)
                f.reaction_s = r.t[k] - t0;
            worst = std::max(worst, dir * (mm[k] - e.to_pa));
        }
        f.overshoot_pct = 100.0 * worst / step;
    } else {
        double worst = 0.0;
        for (std::size_t k = e.begin; k < e.end; ++k)
            if (r.sp[k] > 0.0) worst = std::max(worst, std::abs(mm[k] - r.sp[k]) / r.sp[k]);
        f.overshoot_pct = 100.0 * worst;
    }
    const double t_end = r.t[e.end - 1];
    if (t_end - t0 >= 3.0 * kErrorWindowS) {
        double sum = 0.0;
        std::size_t n = 0;
        for (std::size_t k = e.begin; k < e.end; ++k)
            if (r.t[k] > t_end - kErrorWindowS && r.sp[k] > 0.0) {
                sum += r.p[k] / r.sp[k] - 1.0;
                ++n;
            }
        if (n > 0) f.error_pct = 100.0 * sum / static_cast<double>(n);
    }
    return f;
}

// Reversals per second of the motor where nothing has changed for kSteadyAfterS.
double steady_reversals_per_s(const Record& r, const std::vector<Event>& ev) {
    std::vector<char> steady(r.t.size(), 0);
    std::size_t last_change = 0;
    std::size_t next_event = 0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
        while (next_event < ev.size() && ev[next_event].begin <= k)
            last_change = ev[next_event++].begin;
        if (k > 0 && r.nozzles[k] != r.nozzles[k - 1]) last_change = k;
        steady[k] = r.regulating[k] && r.t[k] - r.t[last_change] >= kSteadyAfterS &&
                    (last_change > 0 || r.t[k] >= kSteadyAfterS);
    }
    int reversals = 0;
    std::size_t n = 0;
    double last_u = 0.0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
        if (steady[k]) {
            ++n;
            if (r.u[k] * last_u < 0.0) ++reversals;
        }
        if (r.u[k] != 0.0) last_u = r.u[k];
    }
    return n > 0 ? reversals / (static_cast<double>(n) * kDt) : 0.0;
}

double max_or(const std::vector<std::optional<double>>& v, bool& all) {
    double m = 0.0;
    all = true;
    for (const auto& x : v) {
        if (!x)
            all = false;
        else
            m = std::max(m, *x);
    }
    return m;
}

BenchmarkResult evaluate(const Record& r, std::string_view scenario, std::string_view controller) {
    BenchmarkResult res;
    res.controller = std::string(controller);
    const auto mm = moving_mean(r.p, static_cast<std::size_t>(std::lround(kWindowS / kDt)));
    const auto ev = find_events(r);
    std::vector<EventFigures> figs;
    // In the field the set-point follows the speed: a recovery is back inside for a second.
    const double stay_s = scenario == "field" ? 1.0 : 0.0;
    for (const auto& e : ev)
        figs.push_back(measure(r, mm, e, stay_s));

    std::vector<std::optional<double>> settles;
    for (const auto& f : figs) {
        settles.push_back(f.settle_s);
        res.overshoot_pct = std::max(res.overshoot_pct, f.overshoot_pct);
        if (f.error_pct && std::abs(*f.error_pct) > std::abs(res.steady_state_error_pct))
            res.steady_state_error_pct = *f.error_pct;
    }
    bool all = true;
    const double worst = max_or(settles, all);
    if (all && !settles.empty()) res.settle_s = worst;
    res.reversals_per_s = steady_reversals_per_s(r, ev);
    const std::size_t first = ev.empty() ? 0 : ev.front().begin;
    for (std::size_t k = first; k < r.t.size(); ++k)
        if (r.regulating[k]) res.iae_bar_s += std::abs(mm[k] - r.sp[k]) / kPa * kDt;

    auto settle_of = [&](std::size_t i) {
        return i < figs.size() ? figs[i].settle_s : std::nullopt;
    };
    if (scenario == "step") {
        // Events: 0 is the step up, 1 the step down.
        res.extra.push_back({"settle_up_s", settle_of(0)});
        res.extra.push_back({"settle_down_s", settle_of(1)});
        res.extra.push_back({"reaction_up_s", figs.size() > 0 ? figs[0].reaction_s : std::nullopt});
        res.extra.push_back(
            {"reaction_down_s", figs.size() > 1 ? figs[1].reaction_s : std::nullopt});
        res.extra.push_back({"overshoot_up_pct", figs.size() > 0
                                                     ? std::optional(figs[0].overshoot_pct)
                                                     : std::nullopt});
        res.extra.push_back({"overshoot_down_pct", figs.size() > 1
                                                       ? std::optional(figs[1].overshoot_pct)
                                                       : std::nullopt});
        res.extra.push_back({"error_up_pct", figs.size() > 0 ? figs[0].error_pct : std::nullopt});
        res.extra.push_back({"error_down_pct", figs.size() > 1 ? figs[1].error_pct : std::nullopt});
    } else {
        // Recovery after a section switch: its settle time.
        double sum = 0.0;
        int n = 0, never = 0;
        for (const auto& f : figs) {
            if (f.settle_s) {
                sum += *f.settle_s;
                ++n;
            } else {
                ++never;
            }
        }
        res.extra.push_back(
            {"recovery_mean_s", n > 0 && never == 0 ? std::optional(sum / n) : std::nullopt});
        res.extra.push_back({"switches", static_cast<double>(figs.size())});
        res.extra.push_back({"unrecovered", static_cast<double>(never)});
    }
    if (scenario == "field") {
        const rate::NozzleRating& rating = r.rating;
        double area = 0.0, in5 = 0.0, in10 = 0.0;
        for (std::size_t k = 0; k < r.t.size(); ++k) {
            if (r.nozzles[k] == 0 || r.speed[k] <= 0.0) continue;
            const double da = r.speed[k] / 3.6 * r.nozzles[k] * rating.spacing_m * kDt;
            const double q =
                rate::rate_for_pressure_lha(rating, std::max(0.0, r.p_true[k]) / kPa, r.speed[k]);
            const double dev = std::abs(q / r.rate_lha - 1.0);
            area += da;
            if (dev <= 0.05) in5 += da;
            if (dev <= 0.10) in10 += da;
        }
        res.extra.push_back({"area_within_5_pct", area > 0 ? 100.0 * in5 / area : 0.0});
        res.extra.push_back({"area_within_10_pct", area > 0 ? 100.0 * in10 / area : 0.0});
        res.extra.push_back({"area_ha", area * 1e-4});
    }
    return res;
}

Drive drive_for(std::string_view scenario, bool quick) {
    if (scenario == "step") return step_drive(quick);
    if (scenario == "sections") return sections_drive(quick);
    if (scenario == "field") return field_drive(quick);
    throw std::invalid_argument("unknown scenario \"" + std::string(scenario) +
                                "\"; known scenarios: step, sections, field, robust");
}

TracePoint trace_point(const Record& r, std::size_t k) {
    const double rate =
        r.nozzles[k] > 0 && r.speed[k] > 0.0
            ? rate::rate_for_pressure_lha(r.rating, std::max(0.0, r.p_true[k]) / kPa, r.speed[k])
            : 0.0;
    return {r.t[k], r.sp[k] / kPa, r.p[k] / kPa, r.valve[k],
            r.u[k], r.nozzles[k],  r.speed[k],   rate};
}

}  // namespace

std::vector<std::string_view> control_scenario_names() {
    return {"step", "sections", "field", "robust"};
}

std::vector<RobustPoint> robust_grid(bool quick) {
    const std::vector<double> scales =
        quick ? std::vector<double>{0.7, 1.3} : std::vector<double>{0.7, 1.0, 1.3};
    const std::vector<double> delays =
        quick ? std::vector<double>{0.10, 0.25} : std::vector<double>{0.10, 0.15, 0.20, 0.25};
    std::vector<RobustPoint> g;
    for (double km : scales)
        for (double dz : scales)
            for (double hc : delays)
                for (double ho : delays)
                    g.push_back({km, dz, hc, ho});
    return g;
}

BenchmarkResult run_robust_point(const RobustPoint& g, std::string_view controller,
                                 const BenchmarkOptions& options) {
    model::PlantParams p = model::perturbed(options.plant, g.km_scale, g.deadzone_scale);
    p.sensor.seed = options.seed;
    p.valve.delay_closing_s = g.delay_closing_s;
    p.valve.delay_opening_s = g.delay_opening_s;
    return evaluate(run_drive(step_drive(options.quick), controller, p, options.controllers),
                    "step", controller);
}

BenchmarkResult run_control_scenario(std::string_view scenario, std::string_view controller,
                                     const BenchmarkOptions& options,
                                     std::vector<TracePoint>* trace, int trace_every) {
    model::PlantParams plant = options.plant;
    plant.sensor.seed = options.seed;
    if (scenario != "robust") {
        const Drive d = drive_for(scenario, options.quick);
        const Record r = run_drive(d, controller, plant, options.controllers);
        if (trace != nullptr) {
            const auto every = static_cast<std::size_t>(std::max(1, trace_every));
            for (std::size_t k = 0; k < r.t.size(); k += every)
                trace->push_back(trace_point(r, k));
        }
        return evaluate(r, scenario, controller);
    }

    // Robust: the step on every plant of the grid; the controllers keep the nominal design.
    BenchmarkResult res;
    res.controller = std::string(controller);
    const auto grid = robust_grid(options.quick);
    int settled = 0;
    std::vector<double> settle_times;
    double iae_sum = 0.0;
    bool all = true;
    double worst = 0.0;
    for (const auto& g : grid) {
        const BenchmarkResult one = run_robust_point(g, controller, options);
        const bool ok = one.settle_s && std::abs(one.steady_state_error_pct) <= 100.0 * kBand;
        if (ok) {
            ++settled;
            worst = std::max(worst, *one.settle_s);
            settle_times.push_back(*one.settle_s);
        } else {
            all = false;
            settle_times.push_back(std::numeric_limits<double>::infinity());
        }
        res.overshoot_pct = std::max(res.overshoot_pct, one.overshoot_pct);
        if (std::abs(one.steady_state_error_pct) > std::abs(res.steady_state_error_pct))
            res.steady_state_error_pct = one.steady_state_error_pct;
        res.reversals_per_s = std::max(res.reversals_per_s, one.reversals_per_s);
        iae_sum += one.iae_bar_s;
    }
    if (all) res.settle_s = worst;
    res.iae_bar_s = iae_sum / static_cast<double>(grid.size());
    std::sort(settle_times.begin(), settle_times.end());
    const double median = settle_times[settle_times.size() / 2];
    res.extra.push_back({"settled_points", static_cast<double>(settled)});
    res.extra.push_back({"grid_points", static_cast<double>(grid.size())});
    res.extra.push_back(
        {"settle_median_s", std::isfinite(median) ? std::optional(median) : std::nullopt});
    return res;
}

}  // namespace sprayd::sim
