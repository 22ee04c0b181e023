# spraytop, the operator dashboard (ncursesw).
set(CURSES_NEED_NCURSES TRUE)
set(CURSES_NEED_WIDE TRUE)
find_package(Curses REQUIRED)

# The screen as a function of the model, and the keys: no terminal, no socket; the tests link it.
add_library(spraytop_core STATIC units.cpp model.cpp input.cpp frame.cpp plot.cpp screen.cpp
            calibrate_keys.cpp calibrate_screen.cpp record_model.cpp record_screen.cpp)
target_include_directories(spraytop_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spraytop_core PUBLIC nlohmann_json::nlohmann_json sprayd_client PRIVATE sprayd_warnings)

# ncurses stays at the edge: terminal.cpp, and the loop that owns the socket.
add_executable(spraytop main.cpp app.cpp terminal.cpp)
target_include_directories(spraytop SYSTEM PRIVATE ${CURSES_INCLUDE_DIRS})
target_compile_options(spraytop PRIVATE ${CURSES_CFLAGS})
target_compile_definitions(spraytop PRIVATE NCURSES_WIDECHAR=1)
target_link_libraries(spraytop PRIVATE spraytop_core sprayd_client CLI11::CLI11 ${CURSES_LIBRARIES}
                      sprayd_warnings)
set_target_properties(spraytop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS spraytop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
