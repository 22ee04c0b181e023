// The CAN plant I/O closed-loop: a peer runs the evaluation model behind the frames, over a
// SOCK_SEQPACKET pair carrying struct can_frame (the same read/write path as SocketCAN).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>

#include "can/plant_frames.hpp"
#include "can_plant_io.hpp"
#include "control/registry.hpp"
#include "model/evaluation_model.hpp"
#include "rt_loop.hpp"

using namespace sprayd;
using namespace sprayd::daemon;

namespace {
// The far end: a transducer and a motor driver on the evaluation model.
struct Peer {
    explicit Peer(int fd_) : fd(fd_), model(model::PlantParams{}) {
        model.set_nozzles_open(48);
        model.reset_steady(model.steady_angle_deg(2e5));
    }
    ~Peer() {
        if (fd >= 0) ::close(fd);
    }
    // Takes the loop's frames, advances the model 1 ms, reports the pressure.
    void period(bool send_pressure = true) {
        can_frame f{};
        while (::recv(fd, &f, sizeof f, MSG_DONTWAIT) == sizeof f) {
            if (auto v = can::decode_motor(f, layout)) voltage = *v;
            if (auto m = can::decode_sections(f, layout)) sections = *m;
        }
        model.set_nozzles_open(__builtin_popcount(sections) * 8);
        model.step(voltage, 0.001);
        if (send_pressure) send(can::encode_pressure(model.measured_pressure_pa(), layout));
    }
    void send(const can_frame& f) const {
        ASSERT_EQ(::send(fd, &f, sizeof f, 0), static_cast<ssize_t>(sizeof f));
    }
    int fd;
    model::EvaluationModel model;
    can::PlantFrameLayout layout;
    double voltage = 0.0;
    std::uint32_t sections = 0x3F;
};

struct Rig {
    Rig() : sup(control::SafetyParams{}, control::RegulationParams{}, rate::NozzleRating{}) {
        int sv[2];
        EXPECT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
        io = std::make_unique<CanPlantIo>(sv[0], can::PlantFrameLayout{}, 6, 8);
        peer = std::make_unique<Peer>(sv[1]);
        control::ControllerSettings s;
        std::vector<std::unique_ptr<control::Controller>> cs;
        cs.push_back(control::make_controller("sprayd", s, 0.001));
        RtOptions o;
        o.realtime = false;
        rt = std::make_unique<RtLoop>(o, *io, sup, std::move(cs), 0);
    }
    void run(int ms, bool pressure = true) {
        for (int k = 0; k < ms; ++k) {
            peer->period(pressure);
            rt->step_once();
        }
    }
    control::Supervisor sup;
    std::unique_ptr<CanPlantIo> io;
    std::unique_ptr<Peer> peer;
    std::unique_ptr<RtLoop> rt;
};
}  // namespace

TEST(PlantFrames, PressureLayouts) {
    can::PlantFrameLayout l;  // 16 bits little-endian at byte 0, 1 mbar per bit
    can_frame f = can::encode_pressure(3.0e5, l);
    EXPECT_EQ(f.can_id, 0x18FF1080u | CAN_EFF_FLAG);
    EXPECT_EQ(f.data[0], 0xB8);  // 3000 = 0x0BB8
    EXPECT_EQ(f.data[1], 0x0B);
    EXPECT_NEAR(*can::decode_pressure(f, l), 3.0e5, 1e-6);
    l.pressure_big_endian = true;
    l.pressure_byte = 2;
    l.pressure_signed = true;
    f = can::encode_pressure(-0.5e5, l);
    EXPECT_EQ(f.data[2], 0xFE);  // -500 = 0xFE0C
    EXPECT_EQ(f.data[3], 0x0C);
    EXPECT_NEAR(*can::decode_pressure(f, l), -0.5e5, 1e-6);
    f.can_dlc = 3;  // too short for bytes 2-3
    EXPECT_FALSE(can::decode_pressure(f, l).has_value());
}

TEST(PlantFrames, MotorAndSections) {
    can::PlantFrameLayout l;
    can_frame m = can::encode_motor(-12.5, l);
    EXPECT_EQ(m.can_dlc, 2);
    EXPECT_EQ(m.data[0] | (m.data[1] << 8), 0xCF2C);  // -12500 as int16
    EXPECT_NEAR(*can::decode_motor(m, l), -12.5, 1e-9);
    EXPECT_NEAR(*can::decode_motor(can::encode_motor(100.0, l), l), 32.767, 1e-9);  // saturates
    EXPECT_EQ(*can::decode_sections(can::encode_sections(0x2Du, l), l), 0x2Du);
}

TEST(CanPlantIo, RegulatesTheEvaluationModelClosedLoop) {
    Rig r;
    using K = RtCommand::Kind;
    r.rt->push_command({K::set_sections, 0x3F, 0, 0, 0});
    r.rt->push_command({K::set_mode, static_cast<std::uint32_t>(control::Mode::pressure), 0, 0, 0});
    r.rt->push_command({K::set_pressure, 0, 3.0, 0, 0});
    r.run(3000);
    double sum = 0;
    for (int k = 0; k < 500; ++k) {
        r.run(1);
        sum += r.peer->model.sensor_pressure_true_pa();
    }
    EXPECT_NEAR(sum / 500 / 3e5, 1.0, 0.02);
    EXPECT_EQ(r.peer->sections, 0x3Fu);
    EXPECT_GT(r.io->frames_in(), 3000u);
    // No pressure alarm (this rig has no speed source, so speed_fallback may be up).
    EXPECT_EQ(r.sup.alarms() & ~(1u << static_cast<unsigned>(control::Alarm::speed_fallback)), 0u);
}

TEST(CanPlantIo, IgnoresGarbageOtherIdsAndStandardFrames) {
    Rig r;
    r.run(50);
    const auto in0 = r.io->frames_in();
    // A different 29-bit id, the right id as an 11-bit frame, an RTR frame, a short frame and
    // bytes that are not a can_frame at all.
    can::PlantFrameLayout other;
    other.pressure_id = 0x18FF1081;
    r.peer->send(can::encode_pressure(9e5, other));
    can_frame sff = can::encode_pressure(9e5, can::PlantFrameLayout{});
    sff.can_id = 0x080;
    r.peer->send(sff);
    can_frame rtr = can::encode_pressure(9e5, can::PlantFrameLayout{});
    rtr.can_id |= CAN_RTR_FLAG;
    r.peer->send(rtr);
    can_frame shortf = can::encode_pressure(9e5, can::PlantFrameLayout{});
    shortf.can_dlc = 1;
    r.peer->send(shortf);
    const char junk[5] = {1, 2, 3, 4, 5};
    ASSERT_EQ(::send(r.peer->fd, junk, sizeof junk, 0), 5);
    r.rt->step_once();
    EXPECT_EQ(r.io->frames_in(), in0);
    EXPECT_EQ(r.io->frames_ignored(), 5u);
    EXPECT_FALSE(r.sup.alarm(control::Alarm::overpressure));  // none of the 9 bar frames counted
}

TEST(CanPlantIo, SilentTransducerRaisesPressureLostWithin50ms) {
    Rig r;
    r.rt->push_command(
        {RtCommand::Kind::set_mode, static_cast<std::uint32_t>(control::Mode::pressure), 0, 0, 0});
    r.run(200);
    int ms = 0;
    while (!r.sup.alarm(control::Alarm::pressure_lost) && ms < 500) {
        r.run(1, false);
        ++ms;
    }
    EXPECT_LE(ms, 50);
    EXPECT_EQ(r.peer->voltage, 0.0);  // regulation stopped: the valve holds
    r.run(20);
    EXPECT_FALSE(r.sup.alarm(control::Alarm::pressure_lost));
}

namespace {
// Regulating at 3 bar for 1 s on the closed loop, as a field run would be.
void regulate(Rig& r) {
    using K = RtCommand::Kind;
    r.rt->push_command({K::set_sections, 0x3F, 0, 0, 0});
    r.rt->push_command({K::set_mode, static_cast<std::uint32_t>(control::Mode::pressure), 0, 0, 0});
    r.rt->push_command({K::set_pressure, 0, 3.0, 0, 0});
    r.run(1000);
    ASSERT_FALSE(r.sup.alarm(control::Alarm::pressure_lost));
    ASSERT_EQ(r.rt->plant_failures(), 0u);
}
// The newest sample the loop put out.
RtSample last_sample(Rig& r) {
    RtSample s;
    r.rt->drain_samples([&](const RtSample& x) { s = x; });
    return s;
}
}  // namespace

TEST(CanPlantIo, MotorCommandThatCannotBeSentRaisesAnAlarmAndStopsRegulating) {
    Rig r;
    regulate(r);
    ASSERT_TRUE(last_sample(r).regulating);
    // The driver's side stops taking frames (every send now fails with EPIPE), while the
    // transducer's frames keep coming.
    ASSERT_EQ(::shutdown(r.peer->fd, SHUT_RD), 0);
    int ms = 0;
    while (!r.sup.alarm(control::Alarm::plant_io) && ms < 500) {
        r.peer->send(can::encode_pressure(r.peer->model.measured_pressure_pa(), r.peer->layout));
        r.rt->step_once();
        ++ms;
    }
    EXPECT_LE(ms, 2);  // the next period
    // Its own alarm: the transducer is fine, its frames still come.
    EXPECT_FALSE(r.sup.alarm(control::Alarm::pressure_lost));
    EXPECT_GT(r.rt->plant_failures(), 0u);
    EXPECT_EQ(r.rt->last_plant_failure().fault, PlantFault::motor_send);
    EXPECT_EQ(r.rt->last_plant_failure().error, EPIPE);
    const RtSample s = last_sample(r);
    EXPECT_FALSE(s.regulating);
    EXPECT_EQ(s.voltage_v, 0.0);  // what the loop commands now: hold
}

TEST(CanPlantIo, EndOfStreamIsAFailureAndAPeriodStaysShort) {
    Rig r;
    regulate(r);
    ::close(r.peer->fd);  // the bus socket's far end goes away: recv() gives 0
    r.peer->fd = -1;
    const auto t0 = std::chrono::steady_clock::now();
    int ms = 0;
    while (!r.sup.alarm(control::Alarm::pressure_lost) && ms < 500) {
        r.rt->step_once();
        ++ms;
    }
    const double took_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LE(ms, 50);
    EXPECT_LT(took_s / ms, 0.001) << "a period took " << took_s / ms << " s";
    EXPECT_GT(r.io->receive_failures(), 0u);
    EXPECT_GT(r.rt->plant_failures(), 0u);
    EXPECT_TRUE(r.sup.alarm(control::Alarm::plant_io));
    const RtSample s = last_sample(r);
    EXPECT_FALSE(s.regulating);
    EXPECT_NE(s.alarms & (1u << static_cast<unsigned>(control::Alarm::plant_io)), 0u);
}

TEST(CanPlantIo, ReadAndWriteReportTheirFailure) {
    // A descriptor that is no socket at all: recv() and send() fail with ENOTSOCK.
    int p[2];
    ASSERT_EQ(::pipe(p), 0);
    ::close(p[1]);
    CanPlantIo io(p[0], can::PlantFrameLayout{}, 6, 8);
    PlantReading reading;
    const PlantStatus rs = io.read(0.0, reading);
    EXPECT_EQ(rs.fault, PlantFault::receive);
    EXPECT_EQ(rs.error, ENOTSOCK);
    EXPECT_FALSE(reading.pressure_fresh);
    const PlantStatus ws = io.write(0.0, 0.001, 3.0, 0x3F);
    EXPECT_EQ(ws.fault, PlantFault::motor_send);
    EXPECT_EQ(ws.error, ENOTSOCK);
    EXPECT_EQ(io.send_failures(), 2u);  // the motor's frame and the sections'
}

TEST(CanPlantIo, AReadTakesABoundedNumberOfFrames) {
    Rig r;
    r.run(10);
    const auto in0 = r.io->frames_in();
    for (int k = 0; k < CanPlantIo::kMaxFramesPerRead + 20; ++k)
        r.peer->send(can::encode_pressure(2.0e5, r.peer->layout));
    r.rt->step_once();
    EXPECT_EQ(r.io->frames_in() - in0, static_cast<std::uint64_t>(CanPlantIo::kMaxFramesPerRead));
    r.rt->step_once();
    EXPECT_EQ(r.io->frames_in() - in0,
              static_cast<std::uint64_t>(CanPlantIo::kMaxFramesPerRead + 20));
}
