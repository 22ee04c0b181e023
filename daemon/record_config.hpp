// The spray record's settings (docs/RECORD.md): the boom's section widths and antenna offset
// ([boom]), where positions come from ([position]), and the geometry they make.
#pragma once

#include <toml++/toml.h>

#include <vector>

#include "config/toml_reader.hpp"
#include "daemon_config.hpp"
#include "record/boom_geometry.hpp"

namespace sprayd::daemon {

/// [boom] section_widths_m and [position]; the rest of [boom] is read with the boom.
void read_record_settings(const toml::table& doc, config::TableReader& root, DaemonConfig& c,
                          std::vector<config::Problem>& problems);

/// The boom as the coverage sees it.
record::BoomGeometry boom_geometry(const DaemonConfig& c);

}  // namespace sprayd::daemon
