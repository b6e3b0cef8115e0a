# colibri::apps: the command-line front (thin: flags, files, library calls) and the `colibri` executable.
add_library(colibri_apps src/cli.cpp src/common.cpp src/cmd_params.cpp src/cmd_log.cpp src/cmd_simulate.cpp src/cmd_ident.cpp
  src/cmd_tune.cpp src/cmd_report.cpp src/cmd_emulate.cpp src/cmd_fly.cpp src/cmd_import.cpp src/cmd_navdata.cpp
  src/cmd_vision.cpp src/cmd_demo.cpp src/cmd_link.cpp src/marker_svg.cpp
  src/view_session.cpp src/cmd_view.cpp)
add_library(colibri::apps ALIAS colibri_apps)
target_include_directories(colibri_apps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_apps PUBLIC colibri::flight PRIVATE colibri::view colibri::emulator colibri::ardrone colibri::capture colibri::importers colibri::rosbags colibri::calibration colibri::tuning colibri::vision colibri::simflight colibri::flight colibri::missions colibri::ident colibri::report colibri::sim colibri::core CLI11::CLI11 opencv_imgcodecs)
colibri_target_defaults(colibri_apps)

add_executable(colibri src/main.cpp)
target_link_libraries(colibri PRIVATE colibri::apps)
colibri_target_defaults(colibri)
