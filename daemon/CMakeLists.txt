# The daemon: threads, sockets and systemd around the common library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)

add_library(sprayd_daemon STATIC
  daemon_config.cpp
  rt_loop.cpp
  calibration_rt.cpp
  calibration.cpp
  sim_plant_io.cpp
  can_plant_io.cpp
  can_speed_source.cpp
  can_socket.cpp
  lifecycle.cpp
  speed_sources.cpp
  systemd_notify.cpp
  replay_speed_source.cpp
  gpsd_client.cpp
  gpsd_speed_source.cpp
  server.cpp
  session.cpp
  requests.cpp
  request_fields.cpp
  telemetry.cpp
  history_bridge.cpp
  record_config.cpp
  record_bridge.cpp
  record_request.cpp
  record_export.cpp
  position_source.cpp
  position_sim.cpp
  position_gpsd.cpp
  export_service.cpp
  time_base.cpp
  auth.cpp
  peer_lookup.cpp
  paths.cpp
  reload.cpp
  log.cpp
)
target_include_directories(sprayd_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sprayd_daemon PUBLIC sprayd_common sprayd_history sprayd_record Boost::boost Threads::Threads
                                     PRIVATE PkgConfig::LIBGPS PkgConfig::SYSTEMD sprayd_warnings)

add_executable(sprayd main.cpp)
target_link_libraries(sprayd PRIVATE sprayd_daemon CLI11::CLI11 PkgConfig::SYSTEMD sprayd_warnings)
install(TARGETS sprayd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
