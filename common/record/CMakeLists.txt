# The spray record: positions, the boom's geometry and the coverage it sweeps (Boost.Geometry).
add_library(sprayd_record STATIC geo.cpp boom_geometry.cpp coverage.cpp field_track.cpp job_data.cpp
                                 as_applied.cpp job_wire.cpp coverage_raster.cpp)
target_include_directories(sprayd_record PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(sprayd_record PUBLIC Boost::boost sprayd_history nlohmann_json::nlohmann_json PRIVATE sprayd_warnings)
