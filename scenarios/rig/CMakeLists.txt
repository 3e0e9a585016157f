# The single-contact rig: seedsim_rig (the logic, so tests call it without a process) and the
# contact_rig executable. The PNG needs seedsim_io (cairo); without it the rig writes CSV only.
add_library(seedsim_rig STATIC rig.cpp)
target_include_directories(seedsim_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_rig
  PUBLIC seedsim_laws seedsim_common
  PRIVATE seedsim_options tomlplusplus::tomlplusplus)
# (plot.h is checked too: seedsim_io existed before it grew the plotting API.)
if(TARGET seedsim_io AND EXISTS ${PROJECT_SOURCE_DIR}/src/io/plot.h)
  target_sources(seedsim_rig PRIVATE rig_plot.cpp)
  target_link_libraries(seedsim_rig PUBLIC seedsim_io)
  target_compile_definitions(seedsim_rig PUBLIC SEEDSIM_RIG_HAVE_PNG=1)
endif()

add_executable(contact_rig contact_rig.cpp)
target_link_libraries(contact_rig PRIVATE seedsim_rig seedsim_options CLI11::CLI11)
# GCC 12 reports a false -Wrestrict inside std::string's operator+ once InputError::format
# (src/common/error.h) is inlined at -O2 (GCC bug 105651), as in src/io.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_rig PRIVATE -Wno-restrict)
  target_compile_options(contact_rig PRIVATE -Wno-restrict)
endif()
