// The configuration reader (common/config and sprayd.toml's daemon tables): any text. A file
// is either refused with a config::ConfigError that lists its problems, or it loads into
// settings the daemon can start from (the gain bound computed from them is a number). The
// model tables ([plant], [design], [controller]) are read through the same reader.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "config/toml_reader.hpp"
#include "daemon_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace sprayd;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const daemon::DaemonConfig c = daemon::parse_daemon_config(text, "<fuzz>");
        const daemon::GainBound b = daemon::gain_bound(c);
        if (std::isnan(b.e_max)) std::abort();
    } catch (const config::ConfigError& e) {
        if (std::string_view(e.what()).empty()) std::abort();
    }
    return 0;
}
