#include "record/report_stats.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "units/round.hpp"

namespace sprayd::record {

namespace {
// viridis at 0, 1/6, ..., 1: even in lightness, and readable in grey and by most colour-blind.
constexpr std::array<const char*, 7> kRamp = {"#440154", "#443983", "#31688e", "#21918c",
                                              "#35b779", "#90d743", "#fde725"};
constexpr std::size_t kMaxBins = 24;

double error_pct(const AppliedStrip& s) {
    return (s.applied_rate_lha - s.target_rate_lha) / s.target_rate_lha * 100.0;
}

// The area-weighted quantile `q` of (value, weight) pairs.
double quantile(std::vector<std::pair<double, double>> vw, double q) {
    std::sort(vw.begin(), vw.end());
    double total = 0.0;
    for (const auto& [v, w] : vw)
        total += w;
    double acc = 0.0;
    for (const auto& [v, w] : vw) {
        acc += w;
        if (acc >= q * total) return v;
    }
    return vw.empty() ? 0.0 : vw.back().first;
}
}  // namespace

RateStats rate_stats(const AsApplied& map) {
    RateStats r;
    double a = 0.0, t = 0.0, e = 0.0, within = 0.0;
    for (const auto& s : map.strips) {
        if (s.target_rate_lha <= 0.0) continue;
        r.area_m2 += s.area_m2;
        a += s.applied_rate_lha * s.area_m2;
        t += s.target_rate_lha * s.area_m2;
        e += error_pct(s) * s.area_m2;
        if (std::abs(error_pct(s)) <= 5.0) within += s.area_m2;
    }
    if (r.area_m2 <= 0.0) return r;
    r.applied_mean_lha = a / r.area_m2;
    r.target_mean_lha = t / r.area_m2;
    r.error_mean_pct = e / r.area_m2;
    r.within_5pct_share = within / r.area_m2;
    double va = 0.0, ve = 0.0;
    for (const auto& s : map.strips) {
        if (s.target_rate_lha <= 0.0) continue;
        va += std::pow(s.applied_rate_lha - r.applied_mean_lha, 2) * s.area_m2;
        ve += std::pow(error_pct(s) - r.error_mean_pct, 2) * s.area_m2;
    }
    r.applied_sd_lha = std::sqrt(va / r.area_m2);
    r.error_sd_pct = std::sqrt(ve / r.area_m2);
    return r;
}

Histogram error_histogram(const AsApplied& map) {
    std::vector<std::pair<double, double>> vw;
    for (const auto& s : map.strips)
        if (s.target_rate_lha > 0.0 && s.area_m2 > 0.0) vw.emplace_back(error_pct(s), s.area_m2);
    Histogram h;
    const double half = std::max({std::abs(quantile(vw, 0.005)), std::abs(quantile(vw, 0.995)), 0.5});
    for (const double bin : {0.5, 1.0, 2.0, 5.0, 10.0}) {
        h.bin_pct = bin;
        if (2.0 * std::ceil(half / bin - 1e-9) <= static_cast<double>(kMaxBins)) break;
    }
    const auto n = std::min(kMaxBins, 2 * static_cast<std::size_t>(std::ceil(half / h.bin_pct - 1e-9)));
    h.from_pct = -static_cast<double>(n / 2) * h.bin_pct;
    h.share.assign(n, 0.0);
    double total = 0.0;
    for (const auto& [v, w] : vw) {
        const double i = std::floor((v - h.from_pct) / h.bin_pct);
        h.share[static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(n - 1)))] += w;
        total += w;
    }
    if (total > 0.0)
        for (double& s : h.share)
            s /= total;
    return h;
}

namespace {
// The rate below which `share` of the area was sprayed (rates as the exports show them).
double rate_at_area_share(std::vector<std::pair<double, double>> rate_area, double share) {
    std::sort(rate_area.begin(), rate_area.end());
    double total = 0.0;
    for (const auto& [r, a] : rate_area)
        total += a;
    double seen = 0.0;
    for (const auto& [r, a] : rate_area) {
        seen += a;
        if (seen >= share * total) return r;
    }
    return rate_area.back().first;
}
}  // namespace

std::vector<RateClass> rate_classes(const AsApplied& map) {
    if (map.strips.empty()) return {};
    // The rates as the exports show them (0.1 L/ha): a mean of 180 is not 179.99999999.
    std::vector<std::pair<double, double>> rate_area;
    double min_rate = units::round_to(map.strips.front().applied_rate_lha, 0.1), max_rate = min_rate;
    for (const auto& s : map.strips) {
        const double r = units::round_to(s.applied_rate_lha, 0.1);
        rate_area.emplace_back(r, std::max(s.area_m2, 0.0));
        min_rate = std::min(min_rate, r);
        max_rate = std::max(max_rate, r);
    }
    double lo = rate_at_area_share(rate_area, 0.05), hi = rate_at_area_share(rate_area, 0.95);
    if (hi < lo) std::swap(lo, hi);
    double step = 1.0;
    if (hi - lo > 1e-9) {
        const double base = std::pow(10.0, std::floor(std::log10((hi - lo) / 7.0)));
        for (const double m : {1.0, 2.0, 2.5, 5.0, 10.0, 20.0}) {
            step = base * m;
            if (std::floor(hi / step) - std::floor(lo / step) + 1.0 <= 7.0) break;
        }
    }
    const double first = std::floor(lo / step) * step;
    const auto n = static_cast<std::size_t>(std::floor(hi / step) - std::floor(lo / step)) + 1;
    std::vector<RateClass> out;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t c = n == 1 ? 3 : (i * (kRamp.size() - 1) + (n - 1) / 2) / (n - 1);
        out.push_back({first + static_cast<double>(i) * step,
                       first + static_cast<double>(i + 1) * step, kRamp[c]});
    }
    out.front().open_below = min_rate < out.front().from_lha;
    out.back().open_above = max_rate >= out.back().to_lha;
    return out;
}

std::size_t class_of(const std::vector<RateClass>& classes, double rate_lha) {
    rate_lha = units::round_to(rate_lha, 0.1);
    for (std::size_t i = 0; i < classes.size(); ++i)
        if (rate_lha < classes[i].to_lha) return i;
    return classes.empty() ? 0 : classes.size() - 1;
}

}  // namespace sprayd::record
