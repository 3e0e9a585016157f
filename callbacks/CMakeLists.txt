# seedsim_laws: the contact laws. Depends on Eigen only, never on Bullet, so every law can be
# tested alone (tests/unit). The Bullet glue (bullet_glue.cpp) is compiled into seedsim_engine.
add_library(seedsim_laws STATIC
  laws/parameters.cpp
  laws/history.cpp
  laws/normal.cpp
  laws/tangential.cpp
  laws/contact_law.cpp
  laws/time_step.cpp)
target_include_directories(seedsim_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_laws PUBLIC Eigen3::Eigen PRIVATE seedsim_options)
