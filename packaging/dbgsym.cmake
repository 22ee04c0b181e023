# CPack's post-build step: the -dbgsym packages finished as Debian's own (finish-dbgsym.sh).
foreach(_file IN LISTS CPACK_PACKAGE_FILES)
  if(_file MATCHES "\\.ddeb$")
    execute_process(COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/finish-dbgsym.sh ${_file}
                    RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR "finish-dbgsym.sh failed on ${_file}")
    endif()
  endif()
endforeach()
