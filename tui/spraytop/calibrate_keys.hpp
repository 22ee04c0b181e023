// The calibration screen's keys (docs/CALIBRATE.md): start it (after a confirmation: the boom
// must be open and the valve will move), Esc aborts a running one (the valve holds, the mode goes
// off), y keeps a result (as `sprayctl calibrate --yes`), d discards it. Pure, like input.hpp.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "input.hpp"
#include "model.hpp"

namespace sprayd::spraytop {

inline constexpr int kCalibrateKey = 'C';

/// Opens the screen.
void open_calibrate(Ui& ui);

/// A key while the screen is open; returns the requests to send.
std::vector<nlohmann::json> calibrate_key(Ui& ui, const Model& model, int key, const Now& now);

/// The reply to a `calibrate` request the screen sent.
void calibrate_reply(Ui& ui, Model& model, const nlohmann::json& request,
                     const nlohmann::json& reply, const Now& now);

/// status.calibration's run state: "running", "fitting", "idle" ("" before the first status).
std::string calibrate_state(const Model& model);
/// Whether a result waits for confirmation.
bool calibrate_pending(const Model& model);

}  // namespace sprayd::spraytop
