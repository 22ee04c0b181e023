find_package(benchmark REQUIRED)
add_executable(spraybench spraybench.cpp sim_command.cpp control_command.cpp micro.cpp rt_command.cpp
                          history_command.cpp calibrate_command.cpp record_command.cpp)
target_link_libraries(spraybench PRIVATE sprayd_common sprayd_history sprayd_record sprayd_client CLI11::CLI11 benchmark::benchmark
                                         sprayd_warnings)
install(TARGETS spraybench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT spraybench)
