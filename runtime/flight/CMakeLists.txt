# colibri::flight: the flight loop over a Link, its stages, and the AR.Drone link.
add_library(colibri_flight src/runtime.cpp src/safety.cpp src/tracking.cpp src/scheduling.cpp src/ardrone_link.cpp src/ardrone_link_threads.cpp src/excitation.cpp src/latency.cpp src/gauges.cpp)
add_library(colibri::flight ALIAS colibri_flight)
target_include_directories(colibri_flight PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_flight PUBLIC colibri::estimation colibri::control colibri::missions colibri::vision colibri::core opencv_core PRIVATE colibri::ardrone)
colibri_target_defaults(colibri_flight)
