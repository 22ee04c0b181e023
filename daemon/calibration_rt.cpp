// The loop's side of the commissioning sequence: it becomes the supervisor's controller in
// pressure mode with every section open, and gives the valve back (0 V, mode off, the sections
// and set-point as they were) when it ends or is aborted. The supervisor stays above it.
#include "rt_loop.hpp"

namespace sprayd::daemon {

namespace {
// The alarms after which the sequence cannot trust what it reads or drives.
constexpr std::uint32_t bit(control::Alarm a) {
    return 1u << static_cast<unsigned>(a);
}
constexpr std::uint32_t kStopping = bit(control::Alarm::overpressure) |
                                    bit(control::Alarm::pressure_lost) |
                                    bit(control::Alarm::pressure_out_of_range) |
                                    bit(control::Alarm::pressure_stuck);
}  // namespace

void RtLoop::calibration_command(const RtCommand& c) {
    if (calib_ == nullptr) return;
    if (c.kind == RtCommand::Kind::calibrate_start) {
        if (calibrating_) return;
        saved_sections_ = sup_.sections();
        saved_setpoint_bar_ = sup_.pressure_setpoint_bar();
        calib_->arm();
        sup_.set_controller(calib_);
        sup_.set_sections(c.i);
        sup_.set_mode(control::Mode::pressure);
        calibrating_ = true;
        return;
    }
    if (!calibrating_) return;
    // At once, so that a request queued behind the abort (a mode, a set-point) applies over it.
    calib_->abort(static_cast<calibrate::AbortReason>(c.i));
    end_calibration();
}

void RtLoop::calibration_cycle(const PlantReading& r) {
    if (!calibrating_) return;
    if (sup_.mode() != control::Mode::pressure)
        calib_->abort(calibrate::AbortReason::mode_change);
    else if ((sup_.alarms() & kStopping) != 0u)
        calib_->abort(calibrate::AbortReason::pressure_signal);
    const calibrate::RunState st = calib_->state();
    if (st == calibrate::RunState::done || st == calibrate::RunState::aborted) {
        end_calibration();
        return;
    }
    // The set-point follows the pressure: off_target judges regulation to a set-point, which
    // the sequence does not do.
    sup_.set_pressure_setpoint(std::max(0.0, r.pressure_pa * 1e-5));
}

void RtLoop::end_calibration() {
    sup_.set_mode(control::Mode::off);
    sup_.set_sections(saved_sections_);
    sup_.set_pressure_setpoint(saved_setpoint_bar_);
    sup_.set_controller(controllers_[active_].get());
    calibrating_ = false;
}

}  // namespace sprayd::daemon
