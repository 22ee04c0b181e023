#include "can_speed_source.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>

#include "can/j1939.hpp"
#include "can_socket.hpp"

namespace sprayd::daemon {

namespace j = can::j1939;

std::uint32_t speed_pgn(const std::string& m) {
    if (m == "wheel") return j::kPgnWheelBasedSpeed;
    if (m == "ground") return j::kPgnGroundBasedSpeed;
    if (m == "machine_selected") return j::kPgnMachineSelectedSpeed;
    if (m == "ccvs") return j::kPgnCcvs;
    return 0;
}

std::optional<std::optional<double>> speed_of_frame(const can_frame& f, std::uint32_t pgn,
                                                    int source_address) {
    if (!(f.can_id & CAN_EFF_FLAG) || (f.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)))
        return std::nullopt;
    const j::Id id = j::parse_id(f.can_id & CAN_EFF_MASK);
    if (id.pgn != pgn || (source_address >= 0 && id.source != source_address)) return std::nullopt;
    if (pgn == j::kPgnCcvs) {
        if (const auto m = j::decode_ccvs(f)) return j::forward_speed_kmh(*m);
        return std::nullopt;
    }
    if (const auto m = j::decode_speed_distance(f)) return j::forward_speed_kmh(*m);
    return std::nullopt;
}

std::vector<std::uint32_t> speed_pgns(const std::string& message) {
    if (message == "auto")
        return {j::kPgnMachineSelectedSpeed, j::kPgnGroundBasedSpeed, j::kPgnWheelBasedSpeed,
                j::kPgnCcvs};
    return {speed_pgn(message)};
}

std::string speed_message_name(std::uint32_t pgn) {
    for (const char* m : {"machine_selected", "ground", "wheel", "ccvs"})
        if (speed_pgn(m) == pgn) return m;
    return "";
}

std::optional<can::SpeedFrame> speed_frame_of(const can_frame& f) {
    if (!(f.can_id & CAN_EFF_FLAG) || (f.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)))
        return std::nullopt;
    const j::Id id = j::parse_id(f.can_id & CAN_EFF_MASK);
    if (speed_message_name(id.pgn).empty()) return std::nullopt;
    const auto speed = speed_of_frame(f, id.pgn, -1);
    if (!speed) return std::nullopt;
    return can::SpeedFrame{id.pgn, id.source, *speed};
}

int open_socketcan_speed(const CanSpeedConfig& c) {
    // The PGN sits in bits 8-25 of the identifier (PDU2: PF >= 240, so PS is part of it).
    std::vector<can_filter> filters;
    for (const std::uint32_t pgn : speed_pgns(c.message)) {
        can_filter f{};
        f.can_id = (pgn << 8) | CAN_EFF_FLAG;
        f.can_mask = (0x3FFFFu << 8) | CAN_EFF_FLAG | CAN_RTR_FLAG;
        if (c.source_address >= 0) {
            f.can_id |= static_cast<canid_t>(c.source_address);
            f.can_mask |= 0xFFu;
        }
        filters.push_back(f);
    }
    return open_can_raw(c.interface, filters);
}

namespace {
constexpr double kSenderStale_s = 0.3;  // three missed frames at the usual 100 ms
}

CanSpeedSource::CanSpeedSource(int fd, const CanSpeedConfig& c)
    : fd_(fd), cfg_(c), arbiter_(speed_pgns(c.message), c.source_address, kSenderStale_s) {
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

CanSpeedSource::~CanSpeedSource() {
    if (fd_ >= 0) ::close(fd_);
}

void CanSpeedSource::poll(double t_s, speed::Reading& r) {
    can_frame f{};
    for (int k = 0; k < kMaxFramesPerPoll; ++k) {
        const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT);
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) break;
        if (n <= 0) {
            ++failures_;  // an error, or the end of the stream: the reading goes stale
            break;
        }
        // The kernel filter already picks the frames on a CAN socket; a socketpair has none.
        const auto frame =
            static_cast<std::size_t>(n) == sizeof f ? speed_frame_of(f) : std::nullopt;
        const auto speed = frame ? arbiter_.take(t_s, *frame) : std::nullopt;
        if (!speed) {
            ++ignored_;
            continue;
        }
        ++accepted_;
        // Reverse, error and not available arrive as readings that are not valid.
        r = {t_s, speed->value_or(0.0), speed->has_value()};
    }
    const auto followed = arbiter_.followed();
    followed_pgn_.store(followed.pgn, std::memory_order_relaxed);
    followed_source_.store(followed.source, std::memory_order_relaxed);
}

void CanSpeedSource::add_status(nlohmann::json& status) const {
    const std::uint32_t pgn = followed_pgn_.load(std::memory_order_relaxed);
    nlohmann::json j = {{"setting", cfg_.message}, {"interface", cfg_.interface}};
    if (pgn != 0) {
        j["message"] = speed_message_name(pgn);
        j["pgn"] = pgn;
        j["source_address"] = followed_source_.load(std::memory_order_relaxed);
    } else {
        j["message"] = nullptr;  // no speed frame heard yet
    }
    status["speed_can"] = std::move(j);
}

std::string CanSpeedSource::describe() const {
    return cfg_.message + " speed on " + cfg_.interface;
}

}  // namespace sprayd::daemon
