add_subdirectory(settle)
add_subdirectory(rig)
