# The spray record: positions, the boom's geometry and the coverage it sweeps (Boost.Geometry).
# ISOXML task data is zipped with libzip.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)
add_library(sprayd_record STATIC geo.cpp boom_geometry.cpp coverage.cpp field_track.cpp job_data.cpp
                                 as_applied.cpp isoxml.cpp isoxml_bin.cpp isoxml_task.cpp
                                 isoxml_timelog.cpp isoxml_xml.cpp job_wire.cpp coverage_raster.cpp)
# The shapefile export (shapelib) and the HTML job report.
pkg_check_modules(SHAPELIB REQUIRED IMPORTED_TARGET shapelib)
target_sources(sprayd_record PRIVATE shapefile.cpp shapefile_io.cpp report.cpp report_log.cpp report_stats.cpp
                                     report_svg.cpp)
target_link_libraries(sprayd_record PRIVATE PkgConfig::SHAPELIB)
# The coverage's layers: Clipper's set operations on integer coordinates (docs/RECORD.md).
pkg_check_modules(POLYCLIPPING REQUIRED IMPORTED_TARGET polyclipping)
target_link_libraries(sprayd_record PRIVATE PkgConfig::POLYCLIPPING)
target_include_directories(sprayd_record PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(sprayd_record PUBLIC Boost::boost sprayd_history nlohmann_json::nlohmann_json PRIVATE sprayd_common
                      PkgConfig::LIBZIP sprayd_warnings)
