# colibri::emulator: the simulator behind the AR.Drone's protocol on loopback (colibri emulate).
add_library(colibri_emulator src/emulator.cpp src/firmware.cpp src/channels.cpp)
add_library(colibri::emulator ALIAS colibri_emulator)
target_include_directories(colibri_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_emulator PUBLIC colibri::core colibri::missions colibri::vision PRIVATE colibri::ardrone colibri::sim)
colibri_target_defaults(colibri_emulator)
