# Slide, repose and compare scenario tests (owned by those scenarios).
if(TARGET seedsim_repose)
  seedsim_add_test(test_repose_measure LABEL unit SOURCES test_repose_measure.cpp
    LIBS seedsim_repose)
endif()
if(TARGET seedsim_slide)
  seedsim_add_test(test_slide LABEL scenario SOURCES test_slide.cpp LIBS seedsim_slide)
endif()
if(TARGET seedsim_repose_case)
  seedsim_add_test(test_repose_scenario LABEL scenario SOURCES test_repose_scenario.cpp
    LIBS seedsim_repose_case)
endif()
