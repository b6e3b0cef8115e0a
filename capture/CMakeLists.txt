# colibri::capture: another client's session with the drone, read from a pcap capture (libpcap)
# into a flight log. Its own target, so that libpcap is linked only where a capture is read.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
add_library(colibri_capture src/capture.cpp)
add_library(colibri::capture ALIAS colibri_capture)
target_include_directories(colibri_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_capture PUBLIC colibri::ardrone colibri::core PRIVATE PkgConfig::PCAP)
colibri_target_defaults(colibri_capture)
