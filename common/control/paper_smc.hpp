// The paper's controller, exactly as written: observer (21), sliding surface (22), desired angle
// (23) and control law (39) with u_d = m1 + K_m c1 (29), discretised with a zero-order hold.
// It is the reference the project's own controller is measured against, and stays as written.
#pragma once

#include <string>
#include <vector>

#include "config/toml_reader.hpp"
#include "control/controller.hpp"
#include "model/plant_params.hpp"

namespace sprayd::control {

/// sign(0): the paper's Theorem 4 depends on it (Comment 1: sign(0) = 0 makes dead-zone errors
/// harmless).
enum class SignZero { zero, plus, minus };

struct PaperSmcParams {
    model::ReducedParams design;           // K_m, c0, c1, alpha, beta, gamma (Table II)
    double E = 7.0;                        // observer gain (21), section VIII
    double a = 10.0;                       // attraction rate (28), section VIII
    double hhat_s = 0.0;                   // delay estimate, a design parameter (section VIII)
    double m1_deg_s = 6.84 - 1.71 * 2.72;  // (29): u_d = m1 + K_m c1 = 6.84 deg/s (Table II)
    double u_max_v = 14.0;                 // the tractor's supply
    SignZero sign_zero = SignZero::zero;
    double hhat_max_s = 1.0;  // capacity of the x1-hat history

    double u_d() const { return m1_deg_s + design.km_deg_per_vs * design.c1_v; }  // (29)
};

/// Reads `[controller.paper-smc]`-style keys: E, a, hhat_s, m1_deg_s, u_max_v, sign_zero.
void read_paper_smc_params(config::TableReader& t, PaperSmcParams& p);

class PaperSmc final : public Controller {
  public:
    /// `dt_s` is the control period; the history for h-hat is sized from it here. `name` is what
    /// the registry lists it as: the same law serves "paper-smc" (section VIII's gains) and
    /// "paper-smc-tuned" (E from the delay analysis). `operator_gains`: whether set_gains()
    /// applies (the operator tunes paper-smc; paper-smc-tuned keeps its configured gains).
    explicit PaperSmc(const PaperSmcParams& p, double dt_s = 0.001, std::string name = "paper-smc",
                      bool operator_gains = true);

    std::string_view name() const override { return name_; }
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;

    const PaperSmcParams& params() const { return p_; }
    /// Changes E, a and h-hat between periods (h-hat up to the history's capacity), where
    /// this instance takes the operator's gains. Real-time safe; the caller has checked the
    /// bounds.
    bool set_gains(const Gains& g) override;
    /// x1(t-h) as inferred from the measured pressure through (20).
    double measured_angle_deg() const { return x_meas_; }
    double estimate_deg() const { return xhat_; }

  private:
    double sign(double v) const;
    double delayed_estimate() const;

    PaperSmcParams p_;
    double dt_s_;
    std::string name_;
    bool operator_gains_;
    std::vector<double> history_;  // x1-hat at each period, a ring; sized in the constructor
    std::size_t head_ = 0;
    std::size_t delay_steps_ = 0;
    double xhat_ = 0.0;
    double x_meas_ = 0.0;
    double x_d_ = 0.0;
    double s_ = 0.0;
};

}  // namespace sprayd::control
