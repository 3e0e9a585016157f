# Unit tier: no Bullet, milliseconds each (ctest -L unit).
seedsim_add_test(test_laws LABEL unit
  SOURCES test_law_hertz.cpp test_law_eepa.cpp test_law_energy.cpp test_law_tangential.cpp
    test_law_validate.cpp test_law_impact.cpp
  LIBS seedsim_laws)

# The single-contact rig's library (scenarios/rig); only when the rig is configured.
if(TARGET seedsim_rig)
  seedsim_add_test(test_rig LABEL unit SOURCES test_rig.cpp LIBS seedsim_rig)
endif()
