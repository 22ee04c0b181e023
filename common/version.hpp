// sprayd's release, from the project's version in CMakeLists.txt: the banner, the start-up
// event and `--version` all print this one.
#pragma once

#include <string_view>

namespace sprayd {

/// "0.1.0"
std::string_view release();

}  // namespace sprayd
