# colibri::calibration: the statistics real flights and the simulator are compared on.
add_library(colibri_calibration
  src/calibrate.cpp
  src/statistics.cpp)
add_library(colibri::calibration ALIAS colibri_calibration)
target_include_directories(colibri_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_calibration PUBLIC colibri::core PRIVATE colibri::sim)
colibri_target_defaults(colibri_calibration)
