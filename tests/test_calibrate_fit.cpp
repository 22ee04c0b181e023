// The fits of the commissioning sequence on synthetic data with a known truth.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <cstdio>
#include <fstream>
#include <random>

#include "calibrate/fit.hpp"
#include "calibrate/result_io.hpp"

using namespace sprayd::calibrate;

TEST(CalibrateFit, GaussNewtonFindsAnExponentialAndItsUncertainty) {
    // y = a + b e^(-t/tau), tau = 0.08 s, noise 0.01
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.01);
    std::vector<double> t, y;
    for (int i = 0; i < 500; ++i) {
        t.push_back(i * 0.002);
        y.push_back(1.5 - 0.7 * std::exp(-t.back() / 0.08) + noise(rng));
    }
    auto r = [&](const Eigen::VectorXd& th, Eigen::VectorXd& res) {
        res.resize(static_cast<Eigen::Index>(t.size()));
        for (std::size_t i = 0; i < t.size(); ++i)
            res(static_cast<Eigen::Index>(i)) = th(0) + th(1) * std::exp(-t[i] / th(2)) - y[i];
    };
    Eigen::VectorXd th0(3), step(3);
    th0 << 1.2, -0.5, 0.05;
    step << 1e-6, 1e-6, 1e-6;
    const NlsResult f = gauss_newton(r, th0, step);
    ASSERT_TRUE(f.ok) << f.problem << " at " << f.theta.transpose();
    EXPECT_NEAR(f.theta(2), 0.08, 4.0 * std::sqrt(f.covariance(2, 2)));
    EXPECT_LT(std::sqrt(f.covariance(2, 2)), 0.004);
    EXPECT_NEAR(f.rms, 0.01, 0.002);
}

TEST(CalibrateFit, GaussNewtonRefusesUnknownsTheDataCannotTellApart) {
    // y = (a + b) x: only the sum is told.
    auto r = [](const Eigen::VectorXd& th, Eigen::VectorXd& res) {
        res.resize(20);
        for (int i = 0; i < 20; ++i)
            res(i) = (th(0) + th(1)) * i - 3.0 * i;
    };
    Eigen::VectorXd th0(2), step(2);
    th0 << 1.0, 1.0;
    step << 1e-6, 1e-6;
    const NlsResult f = gauss_newton(r, th0, step);
    EXPECT_FALSE(f.ok);
    EXPECT_NE(f.problem.find("does not tell"), std::string::npos) << f.problem;
}

TEST(CalibrateFit, RippleFrequencyOfALineInNoise) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 0.01);
    std::vector<double> x;
    for (int i = 0; i < 1500; ++i) {
        const double t = i * 0.001;
        // A |sin|-like ripple: the line and its harmonic, on a slow drift.
        x.push_back(3.0 + 0.01 * t + 0.05 * std::cos(2 * std::numbers::pi * 23.37 * t) +
                    0.01 * std::cos(2 * std::numbers::pi * 46.74 * t + 0.3) + noise(rng));
    }
    const RippleFit f = fit_ripple(x, 0.001, 10.0, 60.0);
    ASSERT_TRUE(f.hz.ok()) << f.hz.refused;
    EXPECT_NEAR(f.hz.value, 23.37, 0.02);
    EXPECT_LT(f.hz.sd, 0.02);
    EXPECT_NEAR(f.amplitude, 0.05, 0.003);
}

TEST(CalibrateFit, NoRippleIsRefusedWithAReason) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 0.01);
    std::vector<double> x;
    for (int i = 0; i < 1500; ++i)
        x.push_back(2.0 + noise(rng));
    const RippleFit f = fit_ripple(x, 0.001, 10.0, 60.0);
    EXPECT_FALSE(f.hz.ok());
    EXPECT_NE(f.hz.refused.find("noise"), std::string::npos) << f.hz.refused;
}

// The transducer's pressure of a pulse through the model, with noise, as identify() sees it:
// sqrt of the trailing mean over the ripple's window of 43 samples.
std::vector<double> pulse_record(double t0, double T, double h, double tau, double alpha_sqrt_bar) {
    const double dt = 0.001;
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 0.004);
    std::vector<double> raw = pulse_model(1900, dt, 1.41, 1.9, t0, T, h, tau, 9.0, 0.5,
                                          alpha_sqrt_bar);
    for (auto& x : raw)
        x += noise(rng);
    std::vector<double> s = moving_mean(raw, 43);
    for (auto& x : s)
        x = std::sqrt(x);
    return s;
}

TEST(CalibrateFit, PulseResponseGivesDelayLagAndLevels) {
    const double dt = 0.001, t0 = 0.2, T = 0.12, h = 0.17, tau = 0.075;
    const std::vector<double> s = pulse_record(t0, T, h, tau, 0.0);
    const PulseResponse f = fit_pulse_response(s, dt, 43, t0, T);
    ASSERT_TRUE(f.delay_s.ok()) << f.delay_s.refused;
    EXPECT_NEAR(f.delay_s.value, h, 0.002);
    EXPECT_NEAR(f.lag_s.value, tau, 0.003);
    EXPECT_NEAR(f.level_before.value, 1.41, 1e-3);
    EXPECT_NEAR(f.level_after.value, 1.41 + 1.9 * T, 1e-3);
    EXPECT_GT(f.delay_s.sd, 0.0);
}

TEST(CalibrateFit, TheNozzlesFlowThroughTheHoseAndTheLagIsTheAccumulators) {
    // At 2 bar with Table II's alpha (5.03 sqrt(bar)) the nozzles take 28 % of the flow, through
    // the hose (9 Hz, damping 0.5): the node feels that share of its outflow about 18 ms late.
    // Fitted with the nozzles at the node (alpha 0), the lag comes out several per cent low.
    const double dt = 0.001, t0 = 0.2, T = 0.12, h = 0.17, tau = 0.075, a = 1590.0 / 316.227766;
    const std::vector<double> s = pulse_record(t0, T, h, tau, a);
    const PulseResponse f = fit_pulse_response(s, dt, 43, t0, T, a);
    ASSERT_TRUE(f.lag_s.ok()) << f.lag_s.refused;
    EXPECT_NEAR(f.lag_s.value, tau, 0.002);
    EXPECT_NEAR(f.delay_s.value, h, 0.002);
    EXPECT_NEAR(f.hose_hz, 9.0, 1.0);
    const PulseResponse without = fit_pulse_response(s, dt, 43, t0, T, 0.0);
    ASSERT_TRUE(without.lag_s.ok());
    EXPECT_LT(without.lag_s.value, 0.96 * tau);
    // Started from a fit already near the answer, it ends at the same one.
    const PulseResponse again = fit_pulse_response(s, dt, 43, t0, T, a, &without);
    EXPECT_NEAR(again.lag_s.value, f.lag_s.value, 5e-4);
}

TEST(CalibrateFit, PulseThatMovedNothingIsRefused) {
    std::vector<double> s(1500, 1.3);
    const PulseResponse f = fit_pulse_response(s, 0.001, 43, 0.2, 0.1);
    EXPECT_FALSE(f.delay_s.ok());
}

TEST(CalibrateResultIo, JsonKeysAndTomlRoundTrip) {
    Result r;
    r.km_open = {1.7, 0.02, {}};
    r.km_close = {1.8, 0.03, {}};
    r.c0_open = {2.6, 0.05, {}};
    r.c1_open = {2.9, 0.02, {}};
    r.c0_close = {2.7, 0.05, {}};
    r.c1_close = {2.8, 0.02, {}};
    r.delay_open_s = {0.151, 0.002, {}};
    r.delay_close_s = {0.231, 0.002, {}};
    r.lag_s = {0.09, 0.004, {}};
    r.alpha = {1590, 10, {}};
    r.beta = {-1.04e5, 600, {}};
    r.gamma = {-53.9, 0.3, {}};
    r.ripple_hz = Estimate::refuse("no ripple stands out of the noise");
    r.e_max = 6.7;
    r.suggested = {1.5, 10, 0.235};
    r.angle_reference = true;
    const auto j = to_json(r);
    for (const char* k : {"km_open", "km_close", "c0_open", "c1_open", "c0_close", "c1_close",
                          "delay_open_s", "delay_close_s", "lag_s", "alpha", "beta", "gamma"}) {
        EXPECT_TRUE(j.contains(k)) << k;
        EXPECT_TRUE(j.contains(std::string(k) + "_sd")) << k;
    }
    EXPECT_FALSE(j.contains("ripple_hz"));
    EXPECT_EQ(j["refused"]["ripple_hz"], "no ripple stands out of the noise");
    EXPECT_EQ(j["suggested"]["E"], 1.5);
    EXPECT_EQ(j["e_max"], 6.7);

    const std::string path = testing::TempDir() + "/calibration.toml";
    {
        std::ofstream(path) << to_toml({r, "2026-12-17T09:00:00.000Z", "technician"});
    }
    const Stored back = load_stored(path);
    EXPECT_EQ(back.by, "technician");
    EXPECT_EQ(back.when, "2026-12-17T09:00:00.000Z");
    EXPECT_EQ(to_json(back.result), j);
    std::remove(path.c_str());
}

TEST(CalibrateResultIo, ABrokenFileSaysWhatToDo) {
    const std::string path = testing::TempDir() + "/broken_calibration.toml";
    {
        std::ofstream(path) << "this is = = not toml";
    }
    try {
        (void)load_stored(path);
        FAIL() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("--forget"), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
}
