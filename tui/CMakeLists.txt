# The clients: sprayctl (scripts) and the client library they share.
add_library(sprayd_client STATIC client.cpp number.cpp wording.cpp local_time.cpp)
target_include_directories(sprayd_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sprayd_client PUBLIC sprayd_common sprayd_history PRIVATE sprayd_warnings)

add_executable(sprayctl sprayctl.cpp analyze_command.cpp control_commands.cpp history_commands.cpp
                        calibrate_command.cpp record_options.cpp record_export.cpp record_fetch.cpp
                        record_status.cpp)
target_link_libraries(sprayctl PRIVATE sprayd_client sprayd_history sprayd_record CLI11::CLI11 sprayd_warnings)
install(TARGETS sprayctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_subdirectory(spraytop)
