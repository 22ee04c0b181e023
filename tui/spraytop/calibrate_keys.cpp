#include "calibrate_keys.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {

json request(const char* action) {
    return json{{"class", "calibrate"}, {"action", action}};
}

std::string str(const json& j, const char* k) {
    const auto it = j.find(k);
    return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}

}  // namespace

std::string calibrate_state(const Model& model) {
    return model.calibration.is_object() ? str(model.calibration, "state") : "";
}

bool calibrate_pending(const Model& model) {
    return model.calibration.is_object() && model.calibration.contains("pending") &&
           model.calibration["pending"].is_object();
}

void open_calibrate(Ui& ui) {
    ui.calibrate = CalibrateUi{};
    ui.calibrate.open = true;
}

std::vector<json> calibrate_key(Ui& ui, const Model& model, int key, const Now& now) {
    auto& c = ui.calibrate;
    const std::string state = calibrate_state(model);
    const bool running = state == "running";
    if (key == key::escape) {
        if (running) {
            c.waiting = true;
            c.confirm_start = false;
            return {request("abort")};
        }
        if (c.confirm_start) {
            c.confirm_start = false;
            c.note = "not started";
            return {};
        }
        c.open = false;
        if (calibrate_pending(model))
            say(ui, Tone::info, "the calibration's result still waits: C shows it again",
                now.monotonic_s);
        return {};
    }
    if (c.waiting) return {};  // one request at a time: the reply decides what comes next
    if (c.confirm_start) {
        if (key == 'y' || key == 'Y') {
            c.confirm_start = false;
            c.waiting = true;
            c.problem.clear();
            return {request("start")};
        }
        if (key == 'n' || key == 'N') {
            c.confirm_start = false;
            c.note = "not started";
        }
        return {};
    }
    if (running || state == "fitting") {
        c.note = running ? "running: Esc aborts it (the valve holds, the mode goes off)"
                         : "fitting the record: seconds, longer on a small gas charge";
        return {};
    }
    if (key == key::enter || key == '\r') {
        if (!model.have_status || state.empty()) {
            c.problem = "sprayd's status has no calibration yet: wait, or check the connection";
            return {};
        }
        c.confirm_start = true;
        c.problem.clear();
        c.note.clear();
        return {};
    }
    if (calibrate_pending(model)) {
        if (key == 'y' || key == 'Y') {
            c.waiting = true;
            return {request("confirm")};
        }
        if (key == 'd' || key == 'D') {
            c.waiting = true;
            return {request("discard")};
        }
    }
    c.note = calibrate_pending(model)
                 ? "y keeps the result, d discards it, Enter runs it again, Esc closes"
                 : "Enter starts a calibration, Esc closes";
    return {};
}

void calibrate_reply(Ui& ui, Model& model, const json& req, const json& reply, const Now& now) {
    auto& c = ui.calibrate;
    c.waiting = false;
    const std::string action = str(req, "action");
    if (str(reply, "class") == "error") {
        if (str(reply, "code") == "not_authorized") model.refused_as_read_only = true;
        c.problem = "calibrate " + action + " refused: " + str(reply, "message");
        if (!c.open) say(ui, Tone::error, c.problem, now.monotonic_s);
        return;
    }
    c.problem.clear();
    json& cal = model.calibration;
    if (!cal.is_object()) cal = json::object();
    if (action == "start") {
        cal["state"] = "running";
        cal.erase("pending");
        c.note.clear();  // the progress says it
    } else if (action == "abort") {
        cal["state"] = "idle";  // as sprayd has it now; the next status says the same
        c.note = "aborted: the valve holds and the mode is off";
    } else if (action == "confirm") {
        cal.erase("pending");
        if (reply.contains("calibration")) cal["stored"] = reply["calibration"];
        c.note =
            "kept in " + str(reply, "stored") + "; it takes effect " + str(reply, "takes_effect");
    } else if (action == "discard") {
        cal.erase("pending");
        c.note = "discarded: [design] and the stored calibration are unchanged";
    }
    if (!c.note.empty()) say(ui, Tone::ok, "calibration: " + c.note, now.monotonic_s);
}

}  // namespace sprayd::spraytop
