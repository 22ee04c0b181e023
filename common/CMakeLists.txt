# The library every program links: models, control, configuration.
add_library(sprayd_common STATIC
  config/toml_reader.cpp
  config/settings.cpp
  model/plant_params.cpp
  model/direction_delay.cpp
  model/duct.cpp
  model/evaluation_model.cpp
  model/reduced_model.cpp
  control/paper_smc.cpp
  control/sprayd_controller.cpp
  control/ripple_period.cpp
  control/pid.cpp
  control/valvecal.cpp
  control/oracle.cpp
  control/stability.cpp
  control/registry.cpp
  calibrate/fit.cpp
  calibrate/params.cpp
  calibrate/sequence.cpp
  calibrate/identify.cpp
  calibrate/map_fit.cpp
  calibrate/ripple_mean.cpp
  calibrate/sim_run.cpp
  calibrate/result_io.cpp
  control/supervisor.cpp
  control/boom_switch.cpp
  rate/rate.cpp
  protocol/protocol.cpp
  can/plant_frames.cpp
  can/j1939.cpp
  can/candump.cpp
  can/speed_arbiter.cpp
  speed/selector.cpp
  sim/closed_loop.cpp
  sim/metrics.cpp
  sim/scenario.cpp
  sim/control_benchmark.cpp
  version.cpp
)
target_include_directories(sprayd_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sprayd_common
  PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
  PRIVATE sprayd_warnings)
# Eigen and toml++ are system headers: their warnings are not ours.
set_target_properties(sprayd_common PROPERTIES NO_SYSTEM_FROM_IMPORTED OFF)
# The release, from project(VERSION): one definition for every program.
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS SPRAYD_RELEASE="${PROJECT_VERSION}")
