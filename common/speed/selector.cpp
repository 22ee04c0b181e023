#include "speed/selector.hpp"

#include <cmath>

namespace sprayd::speed {

std::string_view source_name(Source s) {
    switch (s) {
        case Source::can:
            return "can";
        case Source::gpsd:
            return "gpsd";
        case Source::replay:
            return "replay";
        case Source::sim:
            return "sim";
        case Source::fixed:
            return "fixed";
        case Source::count:
            break;
    }
    return "none";
}

std::optional<Source> parse_source(std::string_view s) {
    for (std::size_t i = 0; i < kSourceCount; ++i)
        if (source_name(static_cast<Source>(i)) == s) return static_cast<Source>(i);
    return std::nullopt;
}

Selector::Selector(const SelectorParams& p) : p_(p) {}

bool Selector::usable(const SourceSetting& s, double now_s, const Reading& r) {
    Track& tr = track_[static_cast<std::size_t>(s.source)];
    auto plausible = [&](double t0, double v0) {
        const double dt = std::max(r.t_s - t0, 1e-3);
        return std::abs(r.kmh - v0) / 3.6 / dt <= p_.max_accel_mps2 * s.accel_scale;
    };
    if (r.t_s != tr.seen_t_s) {
        // A new reading: judge it once.
        tr.seen_t_s = r.t_s;
        if (!r.valid) {
            tr.ok = false;  // reverse, error or not available: no speed from here
            tr.cand_n = 0;
        } else if (!tr.ever) {
            tr = {r.t_s, r.kmh, r.t_s, true, true, 0, 0.0, 0.0};  // the very first reading
        } else if (tr.ok && now_s - tr.t_s <= s.stale_s && plausible(tr.t_s, tr.kmh)) {
            tr.t_s = r.t_s;
            tr.kmh = r.kmh;
            tr.cand_n = 0;
        } else {
            // Implausible against the track, or the track is gone: a candidate for a new one,
            // taken once three readings in a row agree with each other.
            if (tr.cand_n > 0 && plausible(tr.cand_t_s, tr.cand_kmh))
                ++tr.cand_n;
            else
                tr.cand_n = 1;
            tr.cand_t_s = r.t_s;
            tr.cand_kmh = r.kmh;
        }
    }
    const bool fresh = tr.ok && now_s - tr.t_s <= s.stale_s;
    if (!fresh && tr.cand_n >= 3) {
        // Adopted for the next period: this one still reports the source as lost.
        tr.ok = true;
        tr.t_s = tr.cand_t_s;
        tr.kmh = tr.cand_kmh;
        tr.cand_n = 0;
    }
    return fresh;
}

Selection Selector::step(double now_s, const Readings& latest) {
    Selection sel;
    std::optional<Source> chosen;
    for (const auto& s : p_.order) {
        if (usable(s, now_s, latest[static_cast<std::size_t>(s.source)]) && !chosen) {
            chosen = s.source;
            sel.kmh = track_[static_cast<std::size_t>(s.source)].kmh;
        }
    }
    sel.has_speed = chosen.has_value();
    sel.active = chosen;
    sel.changed = started_ && chosen != active_;
    // The preferred source is the first configured, but a typed speed (fixed) that nobody has
    // typed yet is not lost: nobody is expected to type one, and its absence is no alarm.
    const SourceSetting* preferred = nullptr;
    for (const auto& s : p_.order) {
        if (s.source == Source::fixed && !track_[static_cast<std::size_t>(s.source)].ever)
            continue;
        preferred = &s;
        break;
    }
    sel.fallback = preferred != nullptr && chosen != preferred->source;
    active_ = chosen;
    started_ = true;
    return sel;
}

}  // namespace sprayd::speed
