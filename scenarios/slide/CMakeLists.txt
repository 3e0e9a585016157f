# slide: the inclined slide (paper 2.3). seedsim_slide holds the case and its outputs, so the
# tests and the compare run use the same code as the executable.
if(TARGET seedsim_scenario)
  add_library(seedsim_slide STATIC slide_case.cpp slide_output.cpp)
  target_include_directories(seedsim_slide PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(seedsim_slide PUBLIC seedsim_scenario PRIVATE seedsim_options)
  add_executable(slide slide.cpp)
  target_link_libraries(slide PRIVATE seedsim_slide seedsim_options)
endif()
