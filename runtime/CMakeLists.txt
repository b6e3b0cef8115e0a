# The flight runtime: estimation, control, missions, vision and the loop that joins them.
add_subdirectory(estimation)
add_subdirectory(control)
add_subdirectory(missions)
add_subdirectory(vision)
add_subdirectory(flight)
