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
    take_offered_controllers();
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

// A confirmed calibration while sprayd runs: the io thread builds the controllers on the new
// design and offers them; the loop swaps them in (no allocation, no freeing: the vectors swap
// their buffers) only with the mode off, where no controller drives the valve, so that the next
// regulation starts on the new design from its bumpless start, as after a restart.
std::uint64_t RtLoop::offer_controllers(std::vector<std::unique_ptr<control::Controller>> set,
                                        const model::ReducedParams& design, int nozzles) {
    auto* s = new ControllerSet{std::move(set), ++sets_offered_, design, nozzles};
    delete offered_.exchange(s, std::memory_order_acq_rel);  // an offer the loop did not take
    return s->number;
}

void RtLoop::free_retired_controllers() {
    delete retired_.exchange(nullptr, std::memory_order_acq_rel);
}

void RtLoop::take_offered_controllers() {
    if (offered_.load(std::memory_order_relaxed) == nullptr) return;
    if (calibrating_ || sup_.mode() != control::Mode::off) return;
    if (retired_.load(std::memory_order_acquire) != nullptr) return;  // not freed yet
    ControllerSet* s = offered_.exchange(nullptr, std::memory_order_acq_rel);
    if (s == nullptr) return;
    if (s->all.size() != controllers_.size()) {  // not the running set's names: refuse it
        retired_.store(s, std::memory_order_release);
        return;
    }
    if (gains_told_)
        for (auto& ctl : s->all)
            ctl->set_gains(gains_);
    std::swap(controllers_, s->all);
    sup_.set_controller(controllers_[active_].get());
    sup_.set_design(s->design, s->nozzles);  // the boom switching's prior; a learnt speed stays
    set_taken_.store(s->number, std::memory_order_release);
    retired_.store(s, std::memory_order_release);  // the old set, for the io thread to free
}

}  // namespace sprayd::daemon
