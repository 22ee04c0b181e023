# The installed files besides the programs, and the .deb packages: sprayd (the daemon, its
# clients, the unit, the configuration, documents and manual pages), spraybench (the
# benchmarks, which pull Google Benchmark), and their -dbgsym packages of debug symbols.
# Included from the top CMakeLists.txt; `cpack -G DEB` in the build directory makes them.

# The Maintainer field names whoever distributes the packages: a dealer or a farm's IT sets
# their own with -DSPRAYD_MAINTAINER="Name <address>" (README.md, "Installing on a tractor unit").
set(SPRAYD_MAINTAINER "sprayd Maintainers <maintainers@sprayd.org>"
    CACHE STRING "The Maintainer of the .deb packages, \"Name <address>\" (whoever distributes them)")
if(NOT SPRAYD_MAINTAINER MATCHES "^[^<>@]*[^<>@ ] <[^<>@ ]+@[^<>@ ]+\\.[^<>@ ]+>$")
  message(FATAL_ERROR "SPRAYD_MAINTAINER is \"${SPRAYD_MAINTAINER}\"; it must be a name and an "
          "address, \"Name <someone@example.com>\" (Debian policy 5.6.2): give "
          "-DSPRAYD_MAINTAINER=\"Your Name <you@your.domain>\"")
endif()
message(STATUS "The packages' Maintainer: ${SPRAYD_MAINTAINER} (-DSPRAYD_MAINTAINER=... to change)")
set(_pkg ${CMAKE_BINARY_DIR}/packaging)
file(MAKE_DIRECTORY ${_pkg}/man ${_pkg}/doc)

# The site's configuration is the conffile; every key with its default is a data file.
install(FILES packaging/sprayd.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/sprayd)
install(FILES etc/sprayd.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/sprayd)
install(DIRECTORY etc/scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/sprayd)
install(FILES packaging/sprayctl.bash-completion
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME sprayctl)

# Documents as installed: the commands are on the PATH, not in build/bin; the benchmarks'
# document is about the source tree and stays there.
install(FILES packaging/README.installed.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME README.md)
file(GLOB _docs RELATIVE ${PROJECT_SOURCE_DIR}/docs ${PROJECT_SOURCE_DIR}/docs/*.md)
list(REMOVE_ITEM _docs BENCHMARKS.md)
foreach(_doc IN LISTS _docs)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/${_doc})
  file(READ ${PROJECT_SOURCE_DIR}/docs/${_doc} _text)
  string(REPLACE "build/bin/" "" _text "${_text}")
  file(WRITE ${_pkg}/doc/${_doc} "${_text}")
  install(FILES ${_pkg}/doc/${_doc} DESTINATION ${CMAKE_INSTALL_DOCDIR})
endforeach()
file(GLOB _figures ${PROJECT_SOURCE_DIR}/docs/*.png)
install(FILES ${_figures} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Debian's copyright and changelog in each package's documents; manual pages compressed.
configure_file(packaging/changelog ${_pkg}/changelog @ONLY)
set(_gz)
macro(sprayd_gzip out in)
  add_custom_command(OUTPUT ${out} COMMAND gzip -9n -c ${in} > ${out} DEPENDS ${in} VERBATIM)
  list(APPEND _gz ${out})
endmacro()
sprayd_gzip(${_pkg}/changelog.gz ${_pkg}/changelog)
set(_man_sprayd sprayd.8 sprayctl.1 spraytop.1 sprayd.toml.5)
foreach(_page IN LISTS _man_sprayd ITEMS spraybench.1)
  sprayd_gzip(${_pkg}/man/${_page}.gz ${PROJECT_SOURCE_DIR}/docs/man/${_page})
endforeach()
add_custom_target(sprayd_packaging_files ALL DEPENDS ${_gz})
foreach(_page IN LISTS _man_sprayd)
  string(REGEX MATCH "[0-9]$" _section ${_page})
  install(FILES ${_pkg}/man/${_page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${_section})
endforeach()
install(FILES ${_pkg}/man/spraybench.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1
        COMPONENT spraybench)
foreach(_component sprayd spraybench)
  install(FILES packaging/copyright ${_pkg}/changelog.gz
          DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/${_component} COMPONENT ${_component})
endforeach()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sprayd)
set(CPACK_PACKAGE_VENDOR "sprayd")
set(CPACK_PACKAGE_CONTACT "${SPRAYD_MAINTAINER}")
# CPack puts a summary of its own before each component's description (whose first line is its
# synopsis) unless the summary is CPack's default: so the default it is.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${CMAKE_PROJECT_NAME} built using CMake")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
    OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL sprayd spraybench)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# sprayd-dbgsym and spraybench-dbgsym: CPack splits the symbols off and strips the programs
# (with CPACK_STRIP_FILES it would strip first and find nothing to split).
set(CPACK_DEBIAN_DEBUGINFO_PACKAGE ON)
set(CPACK_POST_BUILD_SCRIPTS ${PROJECT_SOURCE_DIR}/packaging/dbgsym.cmake)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_DEBIAN_SPRAYD_PACKAGE_NAME sprayd)
set(CPACK_DEBIAN_SPRAYD_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_SPRAYD_PACKAGE_SECTION misc)
set(CPACK_COMPONENT_SPRAYD_DESCRIPTION
    "Boom-pressure controller for agricultural sprayers
sprayd keeps the pressure at the nozzles of a field sprayer at its set-point,
or at the pressure that gives the target application rate at the tractor's
speed, with a 1 kHz real-time control loop that drives the return valve and
the section valves over CAN. Its control law starts from the observer-based
sliding-mode controller of Anthonis et al. for this valve's dead zone and
delay. The package holds the systemd service, the sprayctl command for
scripts, the spraytop dashboard for the cab, and a simulated sprayer.")
set(CPACK_DEBIAN_SPRAYD_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/conffiles
    ${PROJECT_SOURCE_DIR}/packaging/postinst
    ${PROJECT_SOURCE_DIR}/packaging/prerm
    ${PROJECT_SOURCE_DIR}/packaging/postrm)

set(CPACK_DEBIAN_SPRAYBENCH_PACKAGE_NAME spraybench)
set(CPACK_DEBIAN_SPRAYBENCH_PACKAGE_DEPENDS "sprayd (= ${PROJECT_VERSION})")
set(CPACK_DEBIAN_SPRAYBENCH_PACKAGE_SECTION misc)
set(CPACK_COMPONENT_SPRAYBENCH_DESCRIPTION
    "Benchmarks of the sprayd boom-pressure controller
spraybench measures sprayd's control quality on the simulated sprayer and on
a population of plants drawn over real sprayers, the daemon's wake-up
latency, CPU use and request round trip, the history writer and export, and
the cost of one simulator and controller step.")
include(CPack)
