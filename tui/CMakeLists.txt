# The clients: sprayctl (scripts) and, later, spraytop (the dashboard).
add_executable(sprayctl sprayctl.cpp analyze_command.cpp)
target_link_libraries(sprayctl PRIVATE sprayd_common CLI11::CLI11 sprayd_warnings)
install(TARGETS sprayctl RUNTIME DESTINATION bin)
