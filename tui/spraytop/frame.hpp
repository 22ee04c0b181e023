// A screenful of character cells, each a code point and a role (what it means: alarm, pressure,
// key label...). The renderer fills it from the model; the terminal turns roles into colours or,
// without colour, into bold, reverse and underline. Every glyph used is one column wide.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sprayd::spraytop {

enum class Role : std::uint8_t {
    normal,
    dim,
    label,
    value,
    title,       // the top bar
    mode_badge,  // the mode in the top bar
    read_only,   // the read-only badge
    good,        // no alarms, regulating, reconnected
    warn,        // acknowledged alarm, RT overruns, gains near the bound
    alarm,       // an alarm not yet acknowledged, disconnected, beyond the bound
    warn_bar,    // a whole banner row: acknowledged alarm, no news from the daemon
    alarm_bar,   // a whole banner row: an alarm, disconnected
    pressure,    // the pressure trace and the big number
    setpoint,    // the set-point trace
    key,         // a key in the key bar
    key_label,   // what it does
    section_on,
    section_off,
    entry,  // what the operator is typing
    error,  // a refusal
    border,
    count
};

struct Cell {
    char32_t glyph = U' ';
    Role role = Role::normal;
    bool operator==(const Cell&) const = default;
};

class Frame {
  public:
    Frame(int width, int height);
    int width() const { return width_; }
    int height() const { return height_; }
    const Cell& at(int x, int y) const;
    void set(int x, int y, char32_t glyph, Role role);
    void set_role(int x, int y, Role role);

    /// Writes UTF-8 `text` from column x, no further than column `end` (exclusive; -1: the
    /// frame's edge). Returns the column after the last one written.
    int put(int x, int y, std::string_view text, Role role, int end = -1);
    /// Like put, with the text right-aligned so that it ends just before `end`.
    int put_right(int end, int y, std::string_view text, Role role);
    void fill(int x, int y, int w, char32_t glyph, Role role);
    void box(int x, int y, int w, int h, std::string_view title, Role role);

    /// The frame as text, one string per row, trailing blanks removed.
    std::vector<std::string> lines() const;
    std::string text() const;

  private:
    int width_, height_;
    std::vector<Cell> cells_;
};

/// UTF-8 decoding and encoding, and the width of a string in columns (one per code point).
std::u32string decode_utf8(std::string_view text);
std::string encode_utf8(char32_t c);
int columns(std::string_view text);

/// Splits `text` into lines at most `width` columns wide, at spaces where it can.
std::vector<std::string> wrap(std::string_view text, int width);

/// The same glyph in plain ASCII, for a terminal without UTF-8.
char ascii_fallback(char32_t glyph);

}  // namespace sprayd::spraytop
