#include "can/speed_arbiter.hpp"

#include <algorithm>

namespace sprayd::can {

SpeedArbiter::SpeedArbiter(std::span<const std::uint32_t> pgns, int source_address, double stale_s)
    : source_address_(source_address), stale_s_(stale_s) {
    n_pgns_ = std::min(pgns.size(), kMaxMessages);
    std::copy_n(pgns.begin(), n_pgns_, pgns_.begin());
}

int SpeedArbiter::rank(std::uint32_t pgn) const {
    for (std::size_t i = 0; i < n_pgns_; ++i)
        if (pgns_[i] == pgn) return static_cast<int>(i);
    return -1;
}

// The sender's track; a new sender takes the place of the one heard from longest ago.
SpeedArbiter::Track& SpeedArbiter::track(std::uint32_t pgn, int source, double t_s) {
    Track* oldest = &tracks_[0];
    for (auto& t : tracks_) {
        if (t.pgn == pgn && t.source == source) return t;
        if (t.seen_t_s < oldest->seen_t_s) oldest = &t;
    }
    *oldest = Track{pgn, source, -1e300, t_s};
    return *oldest;
}

std::optional<std::optional<double>> SpeedArbiter::take(double t_s, const SpeedFrame& f) {
    const int r = rank(f.pgn);
    if (r < 0 || (source_address_ >= 0 && f.source != source_address_)) return std::nullopt;
    Track& tr = track(f.pgn, f.source, t_s);
    tr.seen_t_s = t_s;
    if (f.kmh) tr.valid_t_s = t_s;
    const bool is_followed = followed_.pgn == f.pgn && followed_.source == f.source;
    if (is_followed) {
        if (f.kmh) return f.kmh;
        // "Not available" from the sender followed: passed on, unless another sender of a
        // followed message has a valid speed now; then that one is followed from its next frame.
        for (const auto& other : tracks_)
            if (other.pgn != 0 && &other != &tr && rank(other.pgn) >= 0 && fresh(other, t_s)) {
                followed_ = {other.pgn, other.source};
                return std::nullopt;
            }
        return f.kmh;
    }
    const Track* cur = nullptr;
    for (const auto& t : tracks_)
        if (t.pgn == followed_.pgn && t.source == followed_.source) cur = &t;
    const bool cur_fresh = cur != nullptr && fresh(*cur, t_s);
    const bool better = f.kmh && (!cur_fresh || r < rank(followed_.pgn));
    if (followed_.pgn == 0 || better) {
        followed_ = {f.pgn, f.source};
        return f.kmh;
    }
    return std::nullopt;  // another sender while the one followed gives a speed
}

}  // namespace sprayd::can
