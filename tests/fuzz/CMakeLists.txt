# Fuzz targets: one fuzz_<name>.cpp per parser of outside input, each defining
# LLVMFuzzerTestOneInput, with its seed corpus in corpus/<name>/.
#
# The ordinary build links each with corpus_driver.cpp and runs it over its corpus as a test
# (seconds), so that the targets keep compiling and every input once found stays fixed. With
# -DSPRAYD_FUZZ=ON (clang; scripts/fuzz) they link libFuzzer and the sanitizers instead.
function(sprayd_fuzz name)
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARGN})
  target_link_libraries(fuzz_${name} PRIVATE sprayd_common sprayd_history sprayd_warnings)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(SPRAYD_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    # -runs=0: only the corpus, once (libFuzzer's own way to replay a directory).
    add_test(NAME fuzz.${name} COMMAND fuzz_${name} -runs=0 ${corpus})
  else()
    target_sources(fuzz_${name} PRIVATE corpus_driver.cpp)
    add_test(NAME fuzz.${name} COMMAND fuzz_${name} ${corpus})
  endif()
  set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT 60)
endfunction()

sprayd_fuzz(protocol)
sprayd_fuzz(candump)
sprayd_fuzz(j1939)
sprayd_fuzz(scenario)
# The daemon's own tables of sprayd.toml: daemon_config.cpp (and record_config.cpp, its [boom]
# widths and [position]) need nothing else of the daemon.
sprayd_fuzz(config ${PROJECT_SOURCE_DIR}/daemon/daemon_config.cpp
            ${PROJECT_SOURCE_DIR}/daemon/record_config.cpp)
target_link_libraries(fuzz_config PRIVATE sprayd_record)
target_include_directories(fuzz_config PRIVATE ${PROJECT_SOURCE_DIR}/daemon)
target_include_directories(fuzz_config SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
# The request dispatcher: a real session and the daemon's request table and handlers.
sprayd_fuzz(dispatch)
target_link_libraries(fuzz_dispatch PRIVATE sprayd_daemon)
