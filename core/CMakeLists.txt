# colibri::core: value types, the model function of eq. (3), the flight-log and parameter files.
add_library(colibri_core
  src/camera_info.cpp
  src/command_history.cpp
  src/consistency.cpp
  src/excitation.cpp
  src/files.cpp
  src/flight_log.cpp
  src/flight_log_write.cpp
  src/log_trim.cpp
  src/odometry.cpp
  src/params_defaults.cpp
  src/params_read.cpp
  src/params_validate.cpp
  src/params_write.cpp
  src/yaml_reader.cpp)
add_library(colibri::core ALIAS colibri_core)
target_include_directories(colibri_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_core PUBLIC Eigen3::Eigen yaml-cpp PRIVATE OpenSSL::Crypto)
colibri_target_defaults(colibri_core)
