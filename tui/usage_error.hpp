// A command line that makes no sense: sprayctl says why and exits 2, without a daemon.
#pragma once

#include <stdexcept>

namespace sprayd::tui {

struct Usage : std::runtime_error {
    using std::runtime_error::runtime_error;
};

}  // namespace sprayd::tui
