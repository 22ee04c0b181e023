#include "frame.hpp"

#include <algorithm>

namespace sprayd::spraytop {

Frame::Frame(int width, int height)
    : width_(std::max(width, 0)),
      height_(std::max(height, 0)),
      cells_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_)) {}

const Cell& Frame::at(int x, int y) const {
    static const Cell blank;
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return blank;
    return cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                  static_cast<std::size_t>(x)];
}

void Frame::set(int x, int y, char32_t glyph, Role role) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x)] = {glyph, role};
}

void Frame::set_role(int x, int y, Role role) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(x)]
        .role = role;
}

int Frame::put(int x, int y, std::string_view text, Role role, int end) {
    if (end < 0 || end > width_) end = width_;
    for (const char32_t c : decode_utf8(text)) {
        if (x >= end) break;
        set(x, y, c, role);
        ++x;
    }
    return x;
}

int Frame::put_right(int end, int y, std::string_view text, Role role) {
    return put(end - columns(text), y, text, role, end);
}

void Frame::fill(int x, int y, int w, char32_t glyph, Role role) {
    for (int i = 0; i < w; ++i)
        set(x + i, y, glyph, role);
}

void Frame::box(int x, int y, int w, int h, std::string_view title, Role role) {
    if (w < 2 || h < 2) return;
    set(x, y, U'┌', role);
    set(x + w - 1, y, U'┐', role);
    set(x, y + h - 1, U'└', role);
    set(x + w - 1, y + h - 1, U'┘', role);
    fill(x + 1, y, w - 2, U'─', role);
    fill(x + 1, y + h - 1, w - 2, U'─', role);
    for (int r = y + 1; r < y + h - 1; ++r) {
        set(x, r, U'│', role);
        set(x + w - 1, r, U'│', role);
    }
    if (!title.empty()) put(x + 2, y, title, Role::label, x + w - 2);
}

std::vector<std::string> Frame::lines() const {
    std::vector<std::string> out;
    for (int y = 0; y < height_; ++y) {
        std::string line;
        int last = -1;
        for (int x = 0; x < width_; ++x)
            if (at(x, y).glyph != U' ') last = x;
        for (int x = 0; x <= last; ++x)
            line += encode_utf8(at(x, y).glyph);
        out.push_back(std::move(line));
    }
    return out;
}

std::string Frame::text() const {
    std::string out;
    for (const auto& line : lines())
        out += line + "\n";
    return out;
}

std::u32string decode_utf8(std::string_view s) {
    std::u32string out;
    for (std::size_t i = 0; i < s.size();) {
        const auto b = static_cast<unsigned char>(s[i]);
        int extra = 0;
        char32_t c = 0;
        if (b < 0x80) {
            c = b;
        } else if ((b & 0xE0) == 0xC0) {
            c = b & 0x1F;
            extra = 1;
        } else if ((b & 0xF0) == 0xE0) {
            c = b & 0x0F;
            extra = 2;
        } else if ((b & 0xF8) == 0xF0) {
            c = b & 0x07;
            extra = 3;
        } else {
            out += U'?';  // not UTF-8: show that something was there
            ++i;
            continue;
        }
        if (i + static_cast<std::size_t>(extra) >= s.size()) {
            out += U'?';  // cut off in the middle of a character
            break;
        }
        for (int k = 1; k <= extra; ++k)
            c = (c << 6) | (static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]) & 0x3F);
        out += c;
        i += 1 + static_cast<std::size_t>(extra);
    }
    return out;
}

std::string encode_utf8(char32_t c) {
    std::string out;
    if (c < 0x80) {
        out += static_cast<char>(c);
    } else if (c < 0x800) {
        out += static_cast<char>(0xC0 | (c >> 6));
        out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
        out += static_cast<char>(0xE0 | (c >> 12));
        out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (c & 0x3F));
    } else {
        out += static_cast<char>(0xF0 | (c >> 18));
        out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (c & 0x3F));
    }
    return out;
}

int columns(std::string_view text) {
    return static_cast<int>(decode_utf8(text).size());
}

std::vector<std::string> wrap(std::string_view text, int width) {
    std::vector<std::string> out;
    if (width <= 0) return out;
    const std::u32string all = decode_utf8(text);
    std::size_t start = 0;
    while (start < all.size()) {
        while (start < all.size() && all[start] == U' ')
            ++start;
        if (start >= all.size()) break;
        std::size_t end = std::min(all.size(), start + static_cast<std::size_t>(width));
        if (end < all.size()) {
            // Break at the last space that fits, unless the word is longer than a line.
            std::size_t space = end;
            while (space > start && all[space] != U' ')
                --space;
            if (space > start) end = space;
        }
        std::string line;
        for (std::size_t i = start; i < end; ++i)
            line += encode_utf8(all[i]);
        out.push_back(std::move(line));
        start = end;
    }
    return out;
}

char ascii_fallback(char32_t g) {
    if (g < 0x80) return static_cast<char>(g);
    if (g >= 0x2800 && g <= 0x28FF) return g == 0x2800 ? ' ' : '*';  // braille dots
    switch (g) {
        case U'─':
        case U'━':
        case U'┄':
            return '-';
        case U'│':
        case U'┃':
            return '|';
        case U'┌':
        case U'┐':
        case U'└':
        case U'┘':
        case U'├':
        case U'┤':
        case U'┬':
        case U'┴':
        case U'┼':
            return '+';
        case U'█':
        case U'▀':
        case U'▄':
        case U'▌':
        case U'▐':
            return '#';
        case U'→':
        case U'≥':
            return '>';
        case U'…':
            return '~';
        case U'·':
            return '.';
        case U'°':
            return 'd';
        case U'µ':
            return 'u';
        case U'↑':
            return '^';
        case U'↓':
            return 'v';
        case U'±':
            return '~';
        case U'▶':
            return '>';
        default:
            return '?';
    }
}

}  // namespace sprayd::spraytop
