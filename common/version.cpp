#include "version.hpp"

namespace sprayd {

std::string_view release() {
    return SPRAYD_RELEASE;
}

}  // namespace sprayd
