cmake_minimum_required(VERSION 3.25)
project(sprayd VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Boom-pressure controller for agricultural sprayers")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

if(DEFINED ENV{CI})
  set(_werror_default ON)
else()
  set(_werror_default OFF)
endif()
option(SPRAYD_WERROR "Treat compiler warnings as errors (on when CI is set)" ${_werror_default})
option(SPRAYD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPRAYD_BUILD_TESTS "Build the test suite" ON)
option(SPRAYD_FUZZ "Build the fuzz targets (tests/fuzz) with libFuzzer, ASan and UBSan (clang)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings apply to the project's own targets only (not to imported headers).
add_library(sprayd_warnings INTERFACE)
target_compile_options(sprayd_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(SPRAYD_WERROR)
  target_compile_options(sprayd_warnings INTERFACE -Werror)
endif()

# Hardening, as Debian builds its packages: fortified libc calls, stack protector, full RELRO
# and immediate binding (the compiler's default PIE stays).
option(SPRAYD_HARDEN "Build with _FORTIFY_SOURCE=2, -fstack-protector-strong and -z relro -z now" ON)
# (Not with the sanitizers, whose own checks the fortified calls would bypass.)
if(SPRAYD_HARDEN AND NOT SPRAYD_FUZZ AND NOT SPRAYD_SANITIZE)
  add_compile_options(-fstack-protector-strong $<$<NOT:$<CONFIG:Debug>>:-D_FORTIFY_SOURCE=2>)
  add_link_options(LINKER:-z,relro LINKER:-z,now)
endif()

if(SPRAYD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SPRAYD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPRAYD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++, or run scripts/fuzz")
  endif()
  # Coverage for libFuzzer in every library the targets link; the targets add -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(Threads REQUIRED)
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix" FORCE)
endif()
include(GNUInstallDirs)

# Everything installs into the sprayd package but spraybench (bench/), a package of its own.
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME sprayd)
add_subdirectory(common)
add_subdirectory(common/history)
add_subdirectory(common/record)
add_subdirectory(daemon)
add_subdirectory(tui)
add_subdirectory(bench)

if(SPRAYD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/fuzz)
endif()

# ---- Installation in FHS places, and a .deb --------------------------------------------------
# sprayd is a system service: it installs under /usr, its configuration in /etc/sprayd, as a
# distribution package would (give -DCMAKE_INSTALL_PREFIX=... for somewhere else).
set(SPRAYD_SBINDIR ${CMAKE_INSTALL_FULL_SBINDIR})
set(SPRAYD_DOCDIR ${CMAKE_INSTALL_FULL_DOCDIR})
configure_file(systemd/sprayd.service.in ${CMAKE_BINARY_DIR}/systemd/sprayd.service @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/systemd/sprayd.service DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
install(FILES systemd/sprayd.sysusers DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d RENAME sprayd.conf)
install(FILES systemd/sprayd.tmpfiles DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/tmpfiles.d RENAME sprayd.conf)
include(packaging/packaging.cmake)
