// What the operator is doing on the screen (typing a set-point, the gains editor, the help) and
// what each key does: keys become requests for the daemon, replies become messages. Pure: no
// terminal and no socket, so every key can be tested as text.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate_ui.hpp"
#include "model.hpp"
#include "units.hpp"

namespace sprayd::spraytop {

/// Keys that are not characters (characters are their Unicode code point).
namespace key {
inline constexpr int up = 0x110001;
inline constexpr int down = 0x110002;
inline constexpr int left = 0x110003;
inline constexpr int right = 0x110004;
inline constexpr int backspace = 0x110005;
inline constexpr int f1 = 0x110006;
inline constexpr int f10 = 0x110007;
inline constexpr int back_tab = 0x110008;
inline constexpr int enter = '\n';
inline constexpr int escape = 27;
inline constexpr int tab = '\t';
inline constexpr int redraw = 12;  // Ctrl-L: the terminal repaints everything
}  // namespace key

enum class Span { ten_seconds, one_minute, ten_minutes };
double span_seconds(Span span);
const char* span_label(Span span);  // "10 s", "60 s", "10 min"

enum class Entry { none, setpoint, rate };
enum class Tone { info, ok, error };

struct GainsEditor {
    bool open = false;
    int field = 0;                    // 0 E, 1 a, 2 hhat
    std::array<std::string, 3> text;  // as typed
    bool fresh = true;                // the first key typed into a field replaces it
    bool confirm_force = false;       // the daemon refused: asking whether to force it
    std::string refusal;              // the daemon's words
    nlohmann::json refused_request;   // what to send again with "force":true
    bool waiting = false;             // sent; the reply has not come yet
    std::string problem;              // what is wrong with what was typed
};

struct Ui {
    Units units;
    Span span = Span::one_minute;
    bool help = false;
    Entry entry = Entry::none;
    std::string entry_text;
    GainsEditor gains;
    CalibrateUi calibrate;  // the calibration screen (calibrate_keys.hpp)
    std::string message;
    Tone tone = Tone::info;
    double message_s = -1e9;  // when the message was set (steady clock)
    bool quit = false;
    int jog_ms = 150;  // per key press; a held key repeats and keeps the valve moving
    double job_stop_asked_s = -1e9;  // when j asked to confirm stopping the running job
    bool ascii = false;              // the terminal has no UTF-8: ASCII digits and plot marks
    bool field = false;              // the field view (f): the job's record and coverage map
    std::string mode_asked;  // the last mode key's mode, until sprayd answers it: keys typed
                             // right after it (p s 3 Enter) act on the mode asked for
};

/// What a request asks for, in the operator's words and units: "set-point 3.00 bar".
std::string describe(const nlohmann::json& request, const Units& units);

inline constexpr double kNudgeShownFor_s = 8.0;
inline constexpr double kErrorShownFor_s = 30.0;

void say(Ui& ui, Tone tone, std::string message, double now_s);

/// Handles one key; returns the requests to send (usually none or one).
std::vector<nlohmann::json> handle_key(Ui& ui, Model& model, int key, const Now& now);

/// The daemon's reply to a request that handle_key made: a message, and what it changed.
void handle_reply(Ui& ui, Model& model, const nlohmann::json& request, const nlohmann::json& reply,
                  const Now& now);

/// A request could not be sent (not connected, or the connection broke while sending).
void handle_not_sent(Ui& ui, const nlohmann::json& request, const std::string& why, double now_s);

/// A number as the operator types it: "3", "2.5", "2,5" (sprayctl's syntax, tui/number.hpp).
/// nullopt if it is not one.
std::optional<double> parse_typed_number(const std::string& text);

/// The gains editor's values as numbers, and whether each field is one.
struct TypedGains {
    std::array<std::optional<double>, 3> values;
};
TypedGains typed_gains(const GainsEditor& editor);

}  // namespace sprayd::spraytop
