#include "wording.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>

#include "config/toml_reader.hpp"
#include "local_time.hpp"

namespace sprayd::tui {

namespace {

void replace_all(std::string& s, const std::string& from, const std::string& to) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
        s.replace(at, from.size(), to);
}

}  // namespace

std::string plain_words(const nlohmann::json& request, std::string message) {
    // The numbers' fields, as the words that come before them on sprayctl's line.
    static const std::pair<const char*, const char*> fields[] = {
        {"set_pressure", "bar"}, {"set_rate", "lha"}, {"set_speed", "kmh"},
        {"jog", "ms"},           {"set_section", "section"}};
    static const std::pair<const char*, const char*> words[] = {
        {"set_pressure", "pressure"}, {"set_rate", "rate"}, {"set_speed", "speed"},
        {"jog", "milliseconds"},      {"set_section", "section"}};
    const std::string cls = request.value("class", "");
    for (std::size_t i = 0; i < std::size(fields); ++i) {
        if (cls != fields[i].first) continue;
        const std::string field = std::string(fields[i].second) + " = ";
        if (message.rfind(field, 0) == 0)
            message.replace(0, field.size(), std::string(words[i].second) + " ");
        replace_all(message, std::string("\"") + fields[i].second + "\"", words[i].second);
    }
    // sprayd says when in UTC; a person reads local time with its zone.
    static const std::string started = "(started ";
    if (const auto at = message.find(started); at != std::string::npos) {
        const auto from = at + started.size();
        if (const auto end = message.find(')', from); end != std::string::npos)
            message.replace(from, end - from, local_time_text(message.substr(from, end - from)));
    }
    return message;
}

std::string command_line_words(const nlohmann::json& request, std::string message) {
    message = plain_words(request, std::move(message));
    replace_all(message, "send \"force\":true", "add --force");
    replace_all(message, "with \"switch\":true", "with --switch");
    replace_all(message, "\"force\":true", "--force");
    replace_all(message, "\"switch\":true", "--switch");
    return message;
}

int report_refusal(const nlohmann::json& request, const nlohmann::json& reply, bool print_json,
                   const char* cmd) {
    // With --json the script reads the error object; the person reads stderr in both cases.
    if (print_json) std::printf("%s\n", reply.dump().c_str());
    std::fprintf(stderr, "sprayctl%s%s: %s: %s\n", *cmd ? " " : "", cmd,
                 reply.value("code", "error").c_str(),
                 command_line_words(request, reply.value("message", "")).c_str());
    return 1;
}

std::string nearest(const std::string& typed, const std::vector<std::string>& known) {
    std::string best;
    std::size_t best_edits = 3;
    for (const auto& k : known) {
        const std::size_t e = k.rfind(typed, 0) == 0 && !typed.empty() ? 1 : config::edit_distance(typed, k);
        if (e < best_edits) {
            best = k;
            best_edits = e;
        }
    }
    return best;
}

namespace {
// "[\"a\",\"b\"]" as "a, b"; the text itself if it is no JSON list of names.
std::string code_list(const std::string& list) {
    const auto j = nlohmann::json::parse(list, nullptr, false);
    if (!j.is_array()) return list;
    std::string out;
    for (const auto& c : j)
        if (c.is_string()) out += (out.empty() ? "" : ", ") + c.get<std::string>();
    return out;
}
}  // namespace

std::string ack_event_text(const std::string& cleared, const std::string& note) {
    const std::string codes = code_list(cleared);
    std::string out = codes.empty() ? "nothing to clear" : "cleared " + codes;
    const std::string still = "still active: ";
    if (note.rfind(still, 0) == 0)
        out += "; still active: " + code_list(note.substr(still.size()));
    else if (!note.empty())
        out += " (" + note + ")";
    return out;
}

}  // namespace sprayd::tui
