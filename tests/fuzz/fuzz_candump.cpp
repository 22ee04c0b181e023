// The candump log parser (common/can/candump): any line, any bytes. A line that parses must
// come back the same through format_candump_line, whatever its interface name or timestamp.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "can/candump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace sprayd::can;
    const std::string_view line(reinterpret_cast<const char*>(data), size);
    std::string why;
    const auto f = parse_candump_line(line, &why);
    if (!f) {
        if (why.empty()) std::abort();  // a refused line always says why
        return 0;
    }
    if (f->frame.can_dlc > 8) std::abort();
    const std::string again = format_candump_line(*f);
    const auto g = parse_candump_line(again, &why);
    if (!g) std::abort();  // what sprayd writes, it reads
    if (g->interface != f->interface || g->frame.can_id != f->frame.can_id ||
        g->frame.can_dlc != f->frame.can_dlc ||
        std::memcmp(g->frame.data, f->frame.data, f->frame.can_dlc) != 0)
        std::abort();
    return 0;
}
