# One executable per experiment. Sub-directories are added when present.
foreach(_sub common settle rig compression drop slide repose compare)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_sub}/CMakeLists.txt)
    add_subdirectory(${_sub})
  endif()
endforeach()
