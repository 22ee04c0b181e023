#include "replay_speed_source.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>

#include "config/toml_reader.hpp"

namespace sprayd::daemon {

ReplaySpeedSource::ReplaySpeedSource(const std::string& file, const CanSpeedConfig& filter,
                                     double time_scale)
    : file_(file), filter_(filter), scale_(time_scale > 0.0 ? time_scale : 0.0) {
    std::ifstream in(file);
    if (!in)
        throw config::ConfigError(file + ": cannot read the candump log", {{file, "cannot read"}});
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        std::string why;
        auto f = can::parse_candump_line(line, &why);
        if (!f)
            throw config::ConfigError(
                file + ":" + std::to_string(n) + ": not a candump -l line: " + why, {{file, why}});
        frames_.push_back(std::move(*f));
    }
    const auto pgns = speed_pgns(filter_.message);
    for (const auto& f : frames_)
        if (const auto sf = speed_frame_of(f.frame))
            if (std::find(pgns.begin(), pgns.end(), sf->pgn) != pgns.end() &&
                (filter_.source_address < 0 || sf->source == filter_.source_address))
                ++ours_;
}

std::string ReplaySpeedSource::describe() const {
    return "replaying " + file_ + " (" + std::to_string(ours_) + " " + filter_.message +
           " frames of " + std::to_string(frames_.size()) + ")";
}

ReplaySpeedSource::~ReplaySpeedSource() {
    stop();
}

void ReplaySpeedSource::start() {
    if (running_.exchange(true)) return;
    thread_ = std::thread([this] { run(); });
}

void ReplaySpeedSource::stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
}

void ReplaySpeedSource::run() {
    using clk = std::chrono::steady_clock;
    // The same choice of message and sender as the live source, on the log's own times.
    can::SpeedArbiter arbiter(speed_pgns(filter_.message), filter_.source_address, 0.3);
    const auto t0 = clk::now();
    const double log0 = frames_.empty() ? 0.0 : frames_.front().t_s;
    for (const auto& lf : frames_) {
        if (!running_) return;
        if (scale_ > 0.0) {
            const auto due = t0 + std::chrono::duration_cast<clk::duration>(
                                      std::chrono::duration<double>((lf.t_s - log0) / scale_));
            while (running_ && clk::now() < due)
                std::this_thread::sleep_for(
                    std::min<clk::duration>(due - clk::now(), std::chrono::milliseconds(20)));
        }
        const auto frame = speed_frame_of(lf.frame);
        const auto speed = frame ? arbiter.take(lf.t_s, *frame) : std::nullopt;
        if (!speed) continue;
        box_.publish(speed->value_or(0.0), speed->has_value());
        // As fast as possible: the next frame once the loop has taken this one.
        while (scale_ <= 0.0 && running_ && !box_.taken())
            std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    finished_ = true;
}

}  // namespace sprayd::daemon
