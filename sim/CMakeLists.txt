# colibri::sim: the `linear` and `ardrone` plants, sensors, wind, the rendered camera, excitation flights.
add_library(colibri_sim
  src/camera.cpp
  src/chessboard.cpp
  src/excite.cpp
  src/model_error.cpp
  src/params.cpp
  src/plant.cpp
  src/random.cpp
  src/replay.cpp
  src/sensors.cpp
  src/simulator.cpp)
add_library(colibri::sim ALIAS colibri_sim)
target_include_directories(colibri_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_sim PUBLIC colibri::core opencv_core PRIVATE opencv_imgproc opencv_calib3d)
colibri_target_defaults(colibri_sim)
