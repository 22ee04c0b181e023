# The spray record: positions, the boom's geometry and the coverage it sweeps (Boost.Geometry).
add_library(sprayd_record STATIC geo.cpp boom_geometry.cpp coverage.cpp field_track.cpp job_data.cpp
                                 as_applied.cpp)
# The shapefile export (shapelib) and the HTML job report.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SHAPELIB REQUIRED IMPORTED_TARGET shapelib)
target_sources(sprayd_record PRIVATE shapefile.cpp shapefile_io.cpp report.cpp report_log.cpp report_stats.cpp
                                     report_svg.cpp)
target_link_libraries(sprayd_record PRIVATE PkgConfig::SHAPELIB)
target_include_directories(sprayd_record PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(sprayd_record PUBLIC Boost::boost sprayd_history nlohmann_json::nlohmann_json PRIVATE sprayd_warnings)
