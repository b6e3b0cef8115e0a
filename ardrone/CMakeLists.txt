# colibri::ardrone: the AR.Drone 2.0's wire protocol (AT commands, navdata, PaVE video and its
# H.264 decoding, sockets), shared by the runtime's link and the emulator. Nothing outside this
# folder sees one of its byte layouts.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavutil libswscale)
add_library(colibri_ardrone src/at_commands.cpp src/navdata.cpp src/pave.cpp src/video_decoder.cpp src/socket.cpp)
add_library(colibri::ardrone ALIAS colibri_ardrone)
target_include_directories(colibri_ardrone PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_ardrone PUBLIC colibri::core opencv_core PRIVATE opencv_imgproc PkgConfig::LIBAV)
colibri_target_defaults(colibri_ardrone)
