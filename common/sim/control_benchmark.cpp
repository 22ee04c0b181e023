#include "sim/control_benchmark.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

#include "control/supervisor.hpp"
#include "model/evaluation_model.hpp"
#include "rate/rate.hpp"
#include "sim/metrics.hpp"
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
    bool ramped = false;  // the set-point is linear between the points (else it steps at each)
    Scenario course;      // speed and sections over time (rate mode, section switching)
    std::uint32_t initial_sections = kAllSections;
    std::uint32_t steady_sections = kAllSections;  // where the plant starts at rest
    double rate_lha = kRateTarget;                 // rate mode's target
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
    for (std::size_t i = 0; i < d.setpoints.size(); ++i) {
        const auto& [ts, b] = d.setpoints[i];
        if (t < ts) {
            if (d.ramped && i > 0) {
                const auto& [t0, b0] = d.setpoints[i - 1];
                bar = b0 + (b - b0) * (t - t0) / (ts - t0);
            }
            break;
        }
        bar = b;
    }
    return bar;
}

// Runs the drive through the supervisor, as the daemon's loop does: read, supervise (which
// updates the controller), switch the sections, hold the voltage for one period.
// `warm`, when given, is the controller to run (one that has already worked on this plant);
// else a fresh one of `controller` is made for the run.
Record run_drive(const Drive& d, std::string_view controller, const model::PlantParams& params,
                 const control::ControllerSettings& settings, control::Controller* warm = nullptr) {
    model::EvaluationModel plant(params);
    const int total = params.nozzle.count;
    plant.set_nozzles_open(nozzles_for(d.steady_sections, total));
    const double start_deg = plant.steady_angle_deg(d.initial_bar * kPa);
    plant.set_nozzles_open(nozzles_for(d.initial_sections, total));
    plant.reset_steady(start_deg);

    control::ControllerSettings s = settings;
    s.oracle_plant = &plant;
    std::unique_ptr<control::Controller> fresh;
    if (warm == nullptr) fresh = control::make_controller(controller, s, kDt);
    control::Controller* ctl = warm != nullptr ? warm : fresh.get();

    rate::NozzleRating rating;
    rating.flow_lpm = params.nozzle.flow_lpm;
    rating.pressure_bar = params.nozzle.pressure_bar;
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{}, rating);
    sup.set_controller(ctl);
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
    r.nozzles.reserve(steps);
    r.regulating.reserve(steps);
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
                                "\"; known scenarios: step, sections, field, robust, population");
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
    return {"step", "sections", "field", "robust", "population"};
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
    if (scenario == "population") return run_population({std::string(controller)}, options).front();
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

// ---------------------------------------------------------------------------------------------
// population
// ---------------------------------------------------------------------------------------------

namespace {

constexpr double kHoldS = kStuckAfterS;  // every step and ramp end is held this long
constexpr double kLeadS = 1.0;           // at rest at the first set-point before the change
constexpr double kQuietS = 2.0;          // reversals count where nothing changed this long

std::uint32_t lowest_sections(int n) {
    return (1u << static_cast<unsigned>(std::clamp(n, 0, kSections))) - 1u;
}

// One step, at rest at its first set-point for kLeadS, then held kHoldS.
Drive step_drive_from_rest(const PopulationStep& st, std::uint32_t sections) {
    Drive d;
    d.initial_bar = st.from_bar;
    d.setpoints = {{0.0, st.from_bar}, {kLeadS, st.to_bar}};
    d.duration_s = kLeadS + kHoldS;
    d.initial_sections = d.steady_sections = sections;
    return d;
}

// One ramp, at rest at its first set-point for kLeadS, its end held kHoldS.
Drive ramp_drive_from_rest(const PopulationRamp& rp, std::uint32_t sections) {
    Drive d;
    d.ramped = true;
    d.initial_bar = rp.from_bar;
    const double t1 = kLeadS + std::abs(rp.to_bar - rp.from_bar) / rp.bar_per_s;
    d.setpoints = {{0.0, rp.from_bar}, {kLeadS, rp.from_bar}, {t1, rp.to_bar}};
    d.duration_s = t1 + kHoldS;
    d.initial_sections = d.steady_sections = sections;
    return d;
}

Trace trace_of(const Record& r) {
    return {r.t, r.p, r.sp};
}

// One pump ripple period of the plant (its base harmonic is at twice the rotation): the judge's
// mean takes a whole period, whatever the pump, so that no ripple is counted as an error.
double ripple_window_s(const model::PlantParams& p) {
    return 60.0 / (2.0 * p.pump.speed_rpm);
}

// Motor reversals while regulating where neither the set-point nor the nozzles have changed
// for kQuietS (a set-point that still follows the speed through its filter is a change).
// A run whose measured boom pressure stayed above the supervisor's overpressure limit for its
// debounce time: the supervisor drove the valve open.
bool passed_overpressure(const Record& r) {
    const control::SafetyParams safety{};
    const double limit_pa = safety.overpressure_bar * kPa;
    double above_s = 0.0;
    for (double p : r.p) {
        above_s = p > limit_pa ? above_s + kDt : 0.0;
        if (above_s >= safety.debounce_s) return true;
    }
    return false;
}

void count_quiet_reversals(const Record& r, PopulationRun& run) {
    double last_change_t = 0.0, last_u = 0.0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
        if (k > 0 && (r.nozzles[k] != r.nozzles[k - 1] ||
                      std::abs(r.sp[k] - r.sp[k - 1]) > 1e-5 * std::abs(r.sp[k - 1])))
            last_change_t = r.t[k];
        if (r.regulating[k] && r.t[k] - last_change_t >= kQuietS) {
            run.quiet_s += kDt;
            if (r.u[k] * last_u < 0.0) run.reversals += 1.0;
        }
        if (r.u[k] != 0.0) last_u = r.u[k];
    }
}

double iae_bar_s(const Record& r, double window_s) {
    const auto mm = moving_mean(r.p, static_cast<std::size_t>(std::lround(window_s / kDt)));
    double iae = 0.0;
    for (std::size_t k = 0; k < r.t.size(); ++k)
        if (r.regulating[k] && r.t[k] >= kLeadS) iae += std::abs(mm[k] - r.sp[k]) / kPa * kDt;
    return iae;
}

std::string bar_name(double bar) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", bar);
    return buf;
}

void keep_trace(const Record& r, std::string name, const BenchmarkOptions& options,
                PopulationRun& run) {
    if (options.trace_every <= 0) return;
    std::vector<TracePoint> tr;
    for (std::size_t k = 0; k < r.t.size(); k += static_cast<std::size_t>(options.trace_every))
        tr.push_back(trace_point(r, k));
    run.traces.emplace_back(std::move(name), std::move(tr));
}

// The warm-up of a warm run: the sprayer's first seconds on this plant's boom in pressure mode,
// moves both ways of none of the measured sizes.
Drive warmup_drive(std::uint32_t sections) {
    Drive d;
    d.initial_bar = 2.5;
    d.setpoints = {{0.0, 2.5}, {1.0, 3.5}, {3.0, 1.5}, {5.0, 4.0}, {7.0, 2.5}};
    d.duration_s = 9.0;
    d.initial_sections = d.steady_sections = sections;
    return d;
}

PopulationRun run_population_plant(const PopulationPlant& pp, std::string_view name,
                                   const BenchmarkOptions& options) {
    const model::PlantParams params = population_params(pp, options.plant);
    const double window_s = ripple_window_s(params);
    const std::uint32_t sections = lowest_sections(pp.sections_open);
    PopulationRun run;
    run.controller = std::string(name);
    const bool warm = is_warm_name(name);
    const std::string_view controller = warm ? base_of_warm_name(name) : name;
    // Cold: a fresh controller for the run. Warm: a fresh controller that has first run the
    // warm-up on a plant like this one, then the run (one warm-up per run: no run depends on
    // another).
    auto run_drive = [&](const Drive& d, std::string_view c, const model::PlantParams& p,
                         const control::ControllerSettings& s) {
        if (!warm) return sim::run_drive(d, c, p, s);
        auto ctl = control::make_controller(c, s, kDt);
        (void)sim::run_drive(warmup_drive(sections), c, p, s, ctl.get());
        return sim::run_drive(d, c, p, s, ctl.get());
    };

    // Every step and every ramp on its own, from rest: one does not start where another failed.
    for (const auto& st : population_steps()) {
        const Record r =
            run_drive(step_drive_from_rest(st, sections), controller, params, options.controllers);
        const Trace tr = trace_of(r);
        const StepFigures f = step_figures(tr, kLeadS, kLeadS + kHoldS, st.from_bar * kPa,
                                           st.to_bar * kPa, kBand, window_s);
        run.settle_s.push_back(f.settle_s);
        run.overshoot_pct.push_back(f.overshoot_pct);
        run.step_error_pct.push_back(error_after_pct(tr, kLeadS, st.to_bar * kPa));
        count_quiet_reversals(r, run);
        run.overpressure_runs += passed_overpressure(r) ? 1 : 0;
        run.iae_bar_s += iae_bar_s(r, window_s);
        keep_trace(r, "step_" + bar_name(st.from_bar) + "-" + bar_name(st.to_bar), options, run);
    }
    for (const auto& rp : population_ramps()) {
        const Drive d = ramp_drive_from_rest(rp, sections);
        const Record r = run_drive(d, controller, params, options.controllers);
        const Trace tr = trace_of(r);
        const double t_end = d.setpoints.back().first;
        run.ramp_error_pct.push_back(tracking_error_pct(tr, kLeadS, t_end, window_s));
        run.ramp_end_error_pct.push_back(error_after_pct(tr, t_end, rp.to_bar * kPa));
        count_quiet_reversals(r, run);
        run.overpressure_runs += passed_overpressure(r) ? 1 : 0;
        run.iae_bar_s += iae_bar_s(r, window_s);
        keep_trace(r,
                   "ramp_" + bar_name(rp.from_bar) + "-" + bar_name(rp.to_bar) + "_" +
                       bar_name(rp.bar_per_s) + "bar_s",
                   options, run);
    }

    // The field run in rate mode on the whole boom, at a rate the nozzles are sized for.
    Drive field = field_drive(options.quick);
    field.rate_lha = kRateTarget * pp.nozzle_flow_scale;
    const Record r = run_drive(field, controller, params, options.controllers);
    const BenchmarkResult fr = evaluate(r, "field", controller);
    for (const auto& m : fr.extra) {
        if (m.name == "area_within_5_pct") run.area_within_5_pct = m.value.value_or(0.0);
        if (m.name == "area_within_10_pct") run.area_within_10_pct = m.value.value_or(0.0);
    }
    count_quiet_reversals(r, run);
    run.field_overpressure = passed_overpressure(r);
    keep_trace(r, "field", options, run);
    return run;
}

double median_of(std::vector<double> v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

std::optional<double> finite(double v) {
    return std::isfinite(v) ? std::optional(v) : std::nullopt;
}

// sprayd at least as good as `other` on step `i`: it settled no later, or neither settled and
// it ended no further off.
bool at_least_as_good(const PopulationRun& mine, const PopulationRun& other, std::size_t i) {
    if (mine.settle_s[i]) return !other.settle_s[i] || *mine.settle_s[i] <= *other.settle_s[i];
    if (other.settle_s[i]) return false;
    const double e_mine = mine.step_error_pct[i] ? std::abs(*mine.step_error_pct[i]) : 1e9;
    const double e_other = other.step_error_pct[i] ? std::abs(*other.step_error_pct[i]) : 1e9;
    return e_mine <= e_other;
}

}  // namespace

bool learns_across_runs(std::string_view controller) {
    return controller == "sprayd";
}

std::string warm_name(std::string_view controller) {
    return std::string(controller) + std::string(kWarmSuffix);
}

bool is_warm_name(std::string_view name) {
    return name.size() > kWarmSuffix.size() && name.ends_with(kWarmSuffix);
}

std::string_view base_of_warm_name(std::string_view name) {
    return is_warm_name(name) ? name.substr(0, name.size() - kWarmSuffix.size()) : name;
}

std::vector<PopulationStep> population_steps() {
    return {{2.0, 3.0}, {3.0, 2.0}, {1.0, 5.0}, {5.0, 1.0}, {2.0, 2.1}, {0.8, 1.0}};
}

std::vector<PopulationRamp> population_ramps() {
    return {{4.0, 1.5, 1.0}, {1.5, 4.0, 1.0}, {4.0, 1.5, 0.25}, {1.5, 4.0, 0.25}};
}

std::vector<PopulationPlant> population_plants(int n, std::int64_t seed) {
    std::vector<PopulationPlant> plants;
    for (int i = 0; i < n; ++i) {
        // Each plant from its own stream: plant i is the same whatever n and the threads.
        std::seed_seq seq{static_cast<std::uint64_t>(seed), static_cast<std::uint64_t>(i)};
        std::mt19937_64 rng(seq);
        auto uniform = [&rng](double lo, double hi) {
            return std::uniform_real_distribution<double>(lo, hi)(rng);
        };
        PopulationPlant p;
        p.index = i;
        p.km_scale = uniform(0.5, 2.0);
        p.coulomb_scale = uniform(0.5, 2.0);
        p.stiction_ratio = uniform(1.0, 2.0);
        p.delay_closing_s = uniform(0.08, 0.32);
        p.delay_opening_s = uniform(0.08, 0.32);
        p.gas_volume_l = uniform(0.2, 2.0);
        p.pump_rpm = uniform(450.0, 1000.0);
        p.nozzle_flow_scale = uniform(0.5, 1.5);
        p.sections_open = std::uniform_int_distribution<int>(1, kSections)(rng);
        p.noise_scale = uniform(1.0, 5.0);
        p.noise_seed = std::uniform_int_distribution<std::int64_t>(0, 2147483647)(rng);
        plants.push_back(p);
    }
    return plants;
}

model::PlantParams population_params(const PopulationPlant& pp, const model::PlantParams& nominal) {
    // K_m through C and F_c with F_s, as the robust grid perturbs them; then F_s from F_c.
    model::PlantParams p = model::perturbed(nominal, pp.km_scale, pp.coulomb_scale);
    p.motor.stiction_nm = p.motor.coulomb_nm * pp.stiction_ratio;
    p.valve.delay_closing_s = pp.delay_closing_s;
    p.valve.delay_opening_s = pp.delay_opening_s;
    p.accumulator.gas_volume_l = pp.gas_volume_l;
    p.pump.speed_rpm = pp.pump_rpm;
    p.nozzle.flow_lpm *= pp.nozzle_flow_scale;
    p.sensor.noise_bar *= pp.noise_scale;
    p.sensor.seed = pp.noise_seed;
    return p;
}

std::vector<BenchmarkResult> run_population(const std::vector<std::string>& controllers,
                                            const BenchmarkOptions& options,
                                            PopulationDetail* detail) {
    PopulationDetail d;
    if (options.only_plant >= 0)
        d.plants = {population_plants(options.only_plant + 1, options.seed).back()};
    else
        d.plants = population_plants(options.plants, options.seed);
    // A controller that learns across runs also runs warm (its name with "-warm"), right after
    // its cold runs; the others learn nothing that survives reset(), so warm they run as cold.
    std::vector<std::string> shown;
    // A warm name asked for explicitly runs warm whatever the controller (to check that a
    // controller that learns nothing across runs gives the same figures warm and cold).
    auto show = [&shown](const std::string& c) {
        if (std::find(shown.begin(), shown.end(), c) == shown.end()) shown.push_back(c);
    };
    for (const auto& c : controllers) {
        if (c == "oracle") continue;
        show(c);
        if (!is_warm_name(c) && learns_across_runs(c)) show(warm_name(c));
    }
    d.controllers = shown;
    d.controllers.emplace_back("oracle");
    if (std::find(controllers.begin(), controllers.end(), "oracle") != controllers.end())
        shown.emplace_back("oracle");
    {
        // An unknown name fails here, before any thread starts.
        model::EvaluationModel probe(options.plant);
        control::ControllerSettings s = options.controllers;
        s.oracle_plant = &probe;
        for (const auto& c : d.controllers)
            (void)control::make_controller(base_of_warm_name(c), s, kDt);
    }
    d.runs.assign(d.plants.size(), {});

    // A pool over the plants: each worker takes the next plant and runs every controller on it.
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const auto jobs =
        static_cast<std::size_t>(options.jobs > 0 ? static_cast<unsigned>(options.jobs) : cores);
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&] {
        for (std::size_t i = next++; i < d.plants.size(); i = next++) {
            try {
                std::vector<PopulationRun> runs;
                for (const auto& c : d.controllers)
                    runs.push_back(run_population_plant(d.plants[i], c, options));
                d.runs[i] = std::move(runs);
            } catch (...) {
                const std::lock_guard lock(failure_mutex);
                if (!failure) failure = std::current_exception();
            }
        }
    };
    std::vector<std::thread> pool;
    for (std::size_t j = 1; j < std::min(jobs, d.plants.size()); ++j)
        pool.emplace_back(work);
    work();
    for (auto& t : pool)
        t.join();
    if (failure) std::rethrow_exception(failure);

    auto results = summarize_population(d, shown);
    if (detail != nullptr) *detail = std::move(d);
    return results;
}

std::vector<BenchmarkResult> summarize_population(const PopulationDetail& d,
                                                  const std::vector<std::string>& controllers) {
    auto index_of = [&d](std::string_view name) -> std::optional<std::size_t> {
        for (std::size_t c = 0; c < d.controllers.size(); ++c)
            if (d.controllers[c] == name) return c;
        return std::nullopt;
    };
    const std::size_t oracle = *index_of("oracle");
    std::vector<std::size_t> baselines;
    for (std::size_t c = 0; c < d.controllers.size(); ++c)
        if (d.controllers[c] != "oracle" && !learns_across_runs(d.controllers[c]) &&
            !is_warm_name(d.controllers[c]))
            baselines.push_back(c);

    std::vector<BenchmarkResult> out;
    for (const auto& name : controllers) {
        const std::size_t c = *index_of(name);
        BenchmarkResult res;
        res.controller = name;
        int cells = 0, settled = 0, stuck_runs = 0, no_yardstick = 0, good_cells = 0;
        int good_plants = 0, overpressure_runs = 0, field_overpressure = 0;
        std::vector<double> ratios, ramp_errors, reversal_rates;
        double worst_settle = 0.0, area5 = 0.0, area10 = 0.0, iae = 0.0;
        double area5_min = std::numeric_limits<double>::infinity();
        bool all_settled = true;
        const bool compare = base_of_warm_name(name) == "sprayd" && !baselines.empty();
        for (const auto& runs : d.runs) {
            const PopulationRun& r = runs[c];
            for (std::size_t i = 0; i < r.settle_s.size(); ++i) {
                ++cells;
                if (r.settle_s[i]) {
                    ++settled;
                    worst_settle = std::max(worst_settle, *r.settle_s[i]);
                } else {
                    all_settled = false;
                }
                res.overshoot_pct = std::max(res.overshoot_pct, r.overshoot_pct[i]);
                const auto ratio = settle_ratio(r.settle_s[i], runs[oracle].settle_s[i]);
                if (ratio)
                    ratios.push_back(*ratio);
                else
                    ++no_yardstick;
                if (compare) {
                    bool good = true;
                    for (auto b : baselines)
                        good = good && at_least_as_good(r, runs[b], i);
                    good_cells += good ? 1 : 0;
                }
            }
            std::vector<std::optional<double>> after = r.step_error_pct;
            after.insert(after.end(), r.ramp_end_error_pct.begin(), r.ramp_end_error_pct.end());
            for (const auto& e : after) {
                stuck_runs += stuck(e) ? 1 : 0;
                if (e && std::abs(*e) > std::abs(res.steady_state_error_pct))
                    res.steady_state_error_pct = *e;
            }
            ramp_errors.insert(ramp_errors.end(), r.ramp_error_pct.begin(), r.ramp_error_pct.end());
            reversal_rates.push_back(r.quiet_s > 0.0 ? r.reversals / r.quiet_s : 0.0);
            area5 += r.area_within_5_pct;
            area10 += r.area_within_10_pct;
            area5_min = std::min(area5_min, r.area_within_5_pct);
            iae += r.iae_bar_s;
            overpressure_runs += r.overpressure_runs;
            field_overpressure += r.field_overpressure ? 1 : 0;
            if (compare) {
                double best = 0.0;
                for (auto b : baselines)
                    best = std::max(best, runs[b].area_within_5_pct);
                good_plants += r.area_within_5_pct >= best ? 1 : 0;
            }
        }
        const auto plants = static_cast<double>(d.runs.size());
        const double worst_ratio = ratios.empty() ? std::numeric_limits<double>::quiet_NaN()
                                                  : *std::max_element(ratios.begin(), ratios.end());
        if (all_settled && cells > 0) res.settle_s = worst_settle;
        res.reversals_per_s =
            reversal_rates.empty()
                ? 0.0
                : std::accumulate(reversal_rates.begin(), reversal_rates.end(), 0.0) / plants;
        res.iae_bar_s = plants > 0 ? iae / plants : 0.0;
        auto pct = [](int n, int of) {
            return of > 0 ? std::optional(100.0 * n / of) : std::nullopt;
        };
        res.extra = {
            {"plants", plants},
            {"step_cells", static_cast<double>(cells)},
            {"settled_pct", pct(settled, cells)},
            {"settle_ratio_median", finite(median_of(ratios))},
            {"settle_ratio_worst", finite(worst_ratio)},
            {"stuck_runs", static_cast<double>(stuck_runs)},
            {"ramp_error_median_pct", finite(median_of(ramp_errors))},
            {"ramp_error_worst_pct",
             ramp_errors.empty()
                 ? std::nullopt
                 : std::optional(*std::max_element(ramp_errors.begin(), ramp_errors.end()))},
            {"area_within_5_pct", plants > 0 ? std::optional(area5 / plants) : std::nullopt},
            {"area_within_5_worst_pct", finite(area5_min)},
            {"area_within_10_pct", plants > 0 ? std::optional(area10 / plants) : std::nullopt},
            {"reversals_worst_per_s",
             reversal_rates.empty()
                 ? std::nullopt
                 : std::optional(*std::max_element(reversal_rates.begin(), reversal_rates.end()))},
            {"cells_at_least_baselines_pct",
             compare ? pct(good_cells, cells) : std::optional<double>()},
            {"plants_area_5_at_least_best_baseline_pct",
             compare ? pct(good_plants, static_cast<int>(d.runs.size())) : std::optional<double>()},
            {"cells_without_oracle", static_cast<double>(no_yardstick)},
            {"overpressure_runs", static_cast<double>(overpressure_runs)},
            {"field_overpressure_plants", static_cast<double>(field_overpressure)},
        };
        out.push_back(std::move(res));
    }
    return out;
}

}  // namespace sprayd::sim
