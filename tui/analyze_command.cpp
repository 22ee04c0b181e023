#include "analyze_command.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "control/stability.hpp"

namespace sprayd::tui {

void add_analyze_command(CLI::App& app, AnalyzeOptions& opt) {
    auto* a = app.add_subcommand(
        "analyze",
        "Stability bounds for the observer gain E of the paper's controller (Theorems 2 and 4, "
        "LMI (31)) and the dominant root of s = -E exp(-s h). Needs no daemon.");
    a->add_option("--hmax", opt.h_max_s, "Largest delay h_max, s")
        ->check(CLI::Range(1e-6, 10.0))
        ->capture_default_str();
    a->add_option("--E,-E", opt.E, "Observer gain E, 1/s")
        ->check(CLI::Range(0.0, 1e6))
        ->capture_default_str();
    auto* c0 = a->add_option("--c0", opt.c0_v, "Coulomb dead zone c0, V (17)")
                   ->check(CLI::Range(0.0, 100.0));
    auto* c1 =
        a->add_option("--c1", opt.c1_v, "Stiction bound c1, V (17)")->check(CLI::Range(0.0, 100.0));
    auto* dm = a->add_option("--delta-max", opt.delta_max_v,
                             "Largest dead-zone deviation Delta_max, V (42); with --c0 and --c1 "
                             "gives Theorem 4")
                   ->check(CLI::Range(0.0, 100.0));
    c0->needs(c1)->needs(dm);
    c1->needs(c0)->needs(dm);
    dm->needs(c0)->needs(c1);
    a->add_flag("--json", opt.json, "Print one JSON object");
}

nlohmann::json analyze(const AnalyzeOptions& opt) {
    using namespace sprayd::control;
    nlohmann::json j;
    const double h = opt.h_max_s;
    j["E"] = opt.E;
    j["h_max_s"] = h;
    j["e_max_theorem2"] = e_max_theorem2(h);
    j["e_max_lmi_analytic"] = e_max_lmi_analytic(h);
    const LmiSearch lmi = lmi31_feasible(opt.E, h);
    j["lmi_numeric"] = {{"feasible", lmi.feasible},
                        {"epsilon", lmi.epsilon},
                        {"max_eigenvalue", lmi.max_eigenvalue}};
    if (opt.c0_v && opt.c1_v && opt.delta_max_v) {
        const auto t4 = e_max_theorem4(h, *opt.c0_v, *opt.c1_v, *opt.delta_max_v);
        if (!t4)
            throw std::invalid_argument(
                "Theorem 4 needs 0 <= c0 <= c1 and 0 <= delta-max <= c1 - c0 (42); got c0 = " +
                std::to_string(*opt.c0_v) + ", c1 = " + std::to_string(*opt.c1_v) +
                ", delta-max = " + std::to_string(*opt.delta_max_v));
        j["e_max_theorem4"] = *t4;
    }
    const auto s = dominant_root(opt.E, h);
    j["dominant_root"] = {{"re", s.real()}, {"im", s.imag()}};
    j["fastest_decay_E"] = fastest_decay_gain(h);
    j["stable"] = opt.E < e_max_theorem2(h);
    return j;
}

int run_analyze(const AnalyzeOptions& opt) {
    const nlohmann::json j = analyze(opt);
    if (opt.json) {
        std::printf("%s\n", j.dump().c_str());
        return 0;
    }
    const double h = opt.h_max_s, E = opt.E;
    const double t2 = j["e_max_theorem2"], lmi = j["e_max_lmi_analytic"];
    std::printf("e_max_theorem2      %.4g 1/s  (Theorem 2: E < pi/(2 h_max), h_max = %g s)\n", t2,
                h);
    std::printf("e_max_lmi_analytic  %.4g 1/s  (LMI (31), Comment 4: E < 1/h_max)\n", lmi);
    const auto& ln = j["lmi_numeric"];
    if (ln["feasible"].get<bool>())
        std::printf(
            "lmi_numeric         feasible for E = %g (epsilon = %.3g, largest eigenvalue %.3g)\n",
            E, ln["epsilon"].get<double>(), ln["max_eigenvalue"].get<double>());
    else
        std::printf(
            "lmi_numeric         infeasible for E = %g (best epsilon = %.3g, largest eigenvalue "
            "%.3g)\n",
            E, ln["epsilon"].get<double>(), ln["max_eigenvalue"].get<double>());
    if (j.contains("e_max_theorem4"))
        std::printf("e_max_theorem4      %.4g 1/s  (Theorem 4: dead-zone deviation up to %g V)\n",
                    j["e_max_theorem4"].get<double>(), *opt.delta_max_v);
    const double re = j["dominant_root"]["re"], im = j["dominant_root"]["im"];
    std::printf(
        "dominant_root       %.4f %s %.4fj 1/s  (of s = -E exp(-s h) at h = h_max; decay time "
        "%s)\n",
        re, im >= 0 ? "+-" : "-", std::abs(im),
        re < 0 ? (std::to_string(-1.0 / re).substr(0, 6) + " s").c_str() : "none: grows");
    std::printf(
        "fastest_decay_E     %.4g 1/s  (E h_max = 1/e: the fastest decay of e' = -E e(t-h))\n",
        j["fastest_decay_E"].get<double>());
    std::printf("stable              %s  (E = %g %s the Theorem 2 bound %.4g)\n",
                j["stable"].get<bool>() ? "yes" : "no", E,
                j["stable"].get<bool>() ? "is below" : "is not below", t2);
    return 0;
}

}  // namespace sprayd::tui
