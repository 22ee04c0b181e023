// The control socket's request parsing (common/protocol, docs/PROTOCOL.md), as the daemon
// does it to every line a client sends: JSON text of at most kMaxLineBytes, the `class`, an
// `id` echoed in the reply, times in "from"/"to" (ISO 8601 or seconds since 1970). The reply
// line must always be one valid JSON object on one line, whatever bytes came in.
//
// The dispatcher (the daemon's request table) gets its own target, fuzz_dispatch, next to this
// one; this target covers what every request goes through before it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include "history/export.hpp"
#include "history/schema.hpp"
#include "protocol/protocol.hpp"

namespace {
using nlohmann::json;
namespace protocol = sprayd::protocol;
namespace history = sprayd::history;

// One line of JSON, whatever the values hold (invalid UTF-8 is replaced, never passed on).
json check_line(const json& j) {
    const std::string line = protocol::to_line(j);
    if (line.empty() || line.back() != '\n' || line.find('\n') != line.size() - 1) std::abort();
    const json back = json::parse(line, nullptr, false);
    if (back.is_discarded()) std::abort();
    return back;
}

void check_reply(const json& reply) {
    const json back = check_line(reply);
    if (!back.is_object() || !back.contains("class") || !back.contains("code")) std::abort();
}

void time_field(const json& v) {
    std::optional<std::int64_t> t;
    // As the daemon reads a time field: a number through its decimal text, or the text itself.
    if (v.is_number()) t = history::parse_time_ms(std::to_string(v.get<double>()));
    if (v.is_string()) t = history::parse_time_ms(v.get<std::string>());
    // Every time accepted is one a person can read back: years 0000 to 9999 (a leap second
    // past the end at most).
    if (t && (*t < -62167219200000 || *t >= 253402300800000 + 61000)) std::abort();
    if (t) (void)history::iso_ms(*t);
}

void one_line(std::string_view text) {
    if (text.size() > protocol::kMaxLineBytes) text = text.substr(0, protocol::kMaxLineBytes);
    const json req = json::parse(text, nullptr, false);
    if (req.is_discarded() || !req.is_object()) {
        check_reply(protocol::error(nullptr, protocol::Error::bad_json, "not a JSON object"));
        return;
    }
    const json id = req.contains("id") ? req["id"] : json();
    std::string cls;
    if (const auto c = req.find("class"); c != req.end() && c->is_string())
        cls = c->get<std::string>();
    for (const char* key : {"from", "to"})
        if (const auto v = req.find(key); v != req.end()) time_field(*v);
    if (const auto t = req.find("table"); t != req.end() && t->is_string())
        (void)history::parse_table(t->get<std::string>());
    // The reply echoes the id and quotes the class back: any text, any bytes.
    check_reply(
        protocol::error(id, protocol::Error::unknown_command, "no request \"" + cls + "\""));
    (void)check_line(req);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // The daemon cuts the stream into lines at '\n'.
    std::string_view rest(reinterpret_cast<const char*>(data), size);
    while (!rest.empty()) {
        const auto nl = rest.find('\n');
        one_line(rest.substr(0, nl));
        if (nl == std::string_view::npos) break;
        rest.remove_prefix(nl + 1);
    }
    return 0;
}
