// The calibration screen's own state (calibrate_keys.hpp, calibrate_screen.hpp): what the
// technician is doing there. The run itself is sprayd's; the screen shows status.calibration.
#pragma once

#include <string>

namespace sprayd::spraytop {

struct CalibrateUi {
    bool open = false;
    bool confirm_start = false;  // asked "start? the valve will move": waiting for y or n
    bool waiting = false;        // a request was sent; its reply has not come yet
    std::string problem;         // sprayd's refusal, in its words
    std::string note;            // what the last reply did
};

}  // namespace sprayd::spraytop
