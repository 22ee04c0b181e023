#include "record/isoxml_xml.hpp"

#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace sprayd::record::isoxml {

namespace {
void escape_into(std::string& out, std::string_view text) {
    for (const char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&apos;";
                break;
            case '\n':
                out += "&#10;";
                break;
            case '\r':
                out += "&#13;";
                break;
            case '\t':
                out += "&#9;";
                break;
            default:
                // Control characters are not allowed in XML 1.0 at all: a blank stands for them.
                if (static_cast<unsigned char>(c) < 0x20) {
                    out += ' ';
                } else {
                    out += c;
                }
        }
    }
}

void write(std::string& out, const Element& e, int depth) {
    out.append(static_cast<std::size_t>(depth) * 2, ' ');
    out += '<';
    out += e.tag;
    for (const auto& [name, value] : e.attributes) {
        out += ' ';
        out += name;
        out += "=\"";
        escape_into(out, value);
        out += '"';
    }
    if (e.children.empty()) {
        out += "/>\n";
        return;
    }
    out += ">\n";
    for (const auto& c : e.children)
        write(out, c, depth + 1);
    out.append(static_cast<std::size_t>(depth) * 2, ' ');
    out += "</" + e.tag + ">\n";
}
}  // namespace

Element& Element::set(std::string name, std::string value) {
    attributes.emplace_back(std::move(name), std::move(value));
    return *this;
}

Element& Element::add(Element child) {
    children.push_back(std::move(child));
    return children.back();
}

std::string ddi_hex(std::uint16_t ddi) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(ddi));
    return buf;
}

std::string local_datetime(std::int64_t unix_ms) {
    const auto t = static_cast<std::time_t>(unix_ms >= 0 ? unix_ms / 1000 : (unix_ms - 999) / 1000);
    std::tm tm{};
    if (::localtime_r(&t, &tm) == nullptr)
        throw std::runtime_error("a job's time cannot be put in local time");
    char date[32], zone[8];
    std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
    std::strftime(zone, sizeof zone, "%z", &tm);  // +0100: xs:dateTime wants +01:00
    const std::string z = zone;
    return std::string(date) + (z.size() == 5 ? z.substr(0, 3) + ":" + z.substr(3) : "Z");
}

std::string to_xml(const Element& root) {
    std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    write(out, root, 0);
    return out;
}

}  // namespace sprayd::record::isoxml
