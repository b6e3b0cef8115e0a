# colibri::vision: the orange mark found, matched and posed in front-camera images (OpenCV).
add_library(colibri_vision src/marker.cpp src/colour_table.cpp src/colour_calibration.cpp src/calibration.cpp)
add_library(colibri::vision ALIAS colibri_vision)
target_include_directories(colibri_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_vision PUBLIC colibri::core opencv_core PRIVATE opencv_imgproc opencv_calib3d)
colibri_target_defaults(colibri_vision)
