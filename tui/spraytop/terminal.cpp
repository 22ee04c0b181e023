#include "terminal.hpp"

#include <curses.h>
#include <langinfo.h>

#include <clocale>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "input.hpp"

namespace sprayd::spraytop {

namespace {

struct Style {
    short foreground;  // -1: the terminal's own
    short background;
    attr_t colour_attributes;  // with colour
    attr_t mono_attributes;    // without: what tells the roles apart
};

// Indexed by Role. Without colour every role that matters keeps a distinct look.
const Style kStyles[] = {
    {-1, -1, A_NORMAL, A_NORMAL},                                    // normal
    {-1, -1, A_DIM, A_DIM},                                          // dim
    {COLOR_CYAN, -1, A_NORMAL, A_NORMAL},                            // label
    {-1, -1, A_BOLD, A_BOLD},                                        // value
    {COLOR_WHITE, COLOR_BLUE, A_BOLD, A_REVERSE},                    // title
    {COLOR_BLACK, COLOR_CYAN, A_BOLD, A_REVERSE | A_BOLD},           // mode_badge
    {COLOR_BLACK, COLOR_YELLOW, A_BOLD, A_REVERSE | A_BOLD},         // read_only
    {COLOR_GREEN, -1, A_NORMAL, A_NORMAL},                           // good
    {COLOR_YELLOW, -1, A_BOLD, A_BOLD},                              // warn
    {COLOR_RED, -1, A_BOLD, A_BOLD | A_UNDERLINE},                   // alarm
    {COLOR_BLACK, COLOR_YELLOW, A_NORMAL, A_REVERSE},                // warn_bar
    {COLOR_WHITE, COLOR_RED, A_BOLD, A_REVERSE | A_BOLD},            // alarm_bar
    {COLOR_GREEN, -1, A_BOLD, A_BOLD},                               // pressure
    {COLOR_YELLOW, -1, A_NORMAL, A_NORMAL},                          // setpoint
    {-1, -1, A_BOLD, A_BOLD},                                        // key
    {COLOR_BLACK, COLOR_CYAN, A_NORMAL, A_REVERSE},                  // key_label
    {COLOR_BLACK, COLOR_GREEN, A_BOLD, A_REVERSE | A_BOLD},          // section_on
    {-1, -1, A_DIM, A_DIM},                                          // section_off
    {COLOR_YELLOW, -1, A_BOLD | A_UNDERLINE, A_BOLD | A_UNDERLINE},  // entry
    {COLOR_RED, -1, A_BOLD, A_BOLD},                                 // error
    {COLOR_BLUE, -1, A_BOLD, A_NORMAL},                              // border
};
static_assert(sizeof kStyles / sizeof kStyles[0] == static_cast<std::size_t>(Role::count));

void use_style(Role role, bool colour) {
    const auto index = static_cast<std::size_t>(role);
    const Style& s = kStyles[index];
    if (colour)
        attr_set(s.colour_attributes, static_cast<short>(index + 1), nullptr);
    else
        attr_set(s.mono_attributes, 0, nullptr);
}

int translate(wint_t ch, int kind) {
    if (kind == KEY_CODE_YES) {
        switch (ch) {
            case KEY_UP:
                return key::up;
            case KEY_DOWN:
                return key::down;
            case KEY_LEFT:
                return key::left;
            case KEY_RIGHT:
                return key::right;
            case KEY_BACKSPACE:
            case KEY_DC:
                return key::backspace;
            case KEY_ENTER:
                return key::enter;
            case KEY_BTAB:
                return key::back_tab;
            case KEY_F(1):
                return key::f1;
            case KEY_F(10):
                return key::f10;
            default:
                return -1;
        }
    }
    if (ch == 127 || ch == 8) return key::backspace;
    if (ch == '\r') return key::enter;
    return static_cast<int>(ch);
}

}  // namespace

Terminal::Terminal(bool monochrome) {
    std::setlocale(LC_ALL, "");
    unicode_ = std::strcmp(nl_langinfo(CODESET), "UTF-8") == 0;
    // newterm rather than initscr: an unknown TERM becomes an error message, not an exit.
    if (newterm(nullptr, stdout, stdin) == nullptr)
        throw std::runtime_error(std::string("cannot use the terminal \"") +
                                 (std::getenv("TERM") ? std::getenv("TERM") : "") +
                                 "\" (is TERM right?)");
    cbreak();
    noecho();
    nonl();
    keypad(stdscr, TRUE);
    nodelay(stdscr, TRUE);
    set_escdelay(25);  // Esc closes things: do not wait a second for an escape sequence
    curs_set(0);
    const char* no_colour = std::getenv("NO_COLOR");
    colour_ = !monochrome && !(no_colour && *no_colour) && has_colors();
    if (colour_) {
        start_color();
        use_default_colors();
        for (std::size_t i = 0; i < static_cast<std::size_t>(Role::count); ++i)
            init_pair(static_cast<short>(i + 1), kStyles[i].foreground, kStyles[i].background);
    }
}

Terminal::~Terminal() {
    endwin();
}

int Terminal::width() const {
    return getmaxx(stdscr);
}
int Terminal::height() const {
    return getmaxy(stdscr);
}

void Terminal::draw(const Frame& frame) {
    const int w = std::min(frame.width(), width()), h = std::min(frame.height(), height());
    std::wstring run;
    for (int y = 0; y < h; ++y) {
        int x = 0;
        while (x < w) {
            const Role role = frame.at(x, y).role;
            const int start = x;
            run.clear();
            while (x < w && frame.at(x, y).role == role) {
                const char32_t g = frame.at(x, y).glyph;
                run += unicode_ ? static_cast<wchar_t>(g) : static_cast<wchar_t>(ascii_fallback(g));
                ++x;
            }
            use_style(role, colour_);
            // The bottom-right cell cannot be written without scrolling; curses says ERR and
            // leaves it blank, which is fine.
            mvaddnwstr(y, start, run.c_str(), static_cast<int>(run.size()));
        }
    }
    attr_set(A_NORMAL, 0, nullptr);
    refresh();
}

void Terminal::repaint() {
    clearok(curscr, TRUE);
}

void Terminal::beep() {
    ::beep();
}

Terminal::Input Terminal::read() {
    Input input;
    for (;;) {
        wint_t ch = 0;
        const int kind = get_wch(&ch);
        if (kind == ERR) break;
        if (kind == KEY_CODE_YES && ch == KEY_RESIZE) {
            input.resized = true;
            continue;
        }
        const int k = translate(ch, kind);
        if (k >= 0) input.keys.push_back(k);
    }
    return input;
}

}  // namespace sprayd::spraytop
