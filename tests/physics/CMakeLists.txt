seedsim_add_test(test_impact LABEL physics SOURCES test_impact.cpp LIBS seedsim_engine)
seedsim_add_test(test_bodies LABEL physics SOURCES test_bodies.cpp LIBS seedsim_engine)
seedsim_add_test(test_energy LABEL physics SOURCES test_energy.cpp LIBS seedsim_engine)
seedsim_add_test(test_walls LABEL physics SOURCES test_walls.cpp LIBS seedsim_output seedsim_io)
