seedsim_add_test(test_impact LABEL physics SOURCES test_impact.cpp LIBS seedsim_engine)
