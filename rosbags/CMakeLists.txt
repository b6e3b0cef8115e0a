# colibri::rosbags: ROS 1 bags recorded with ardrone_autonomy into flight logs (rosbag_storage).
# Debian's rosbag_storage.pc requires a pluginlib.pc that Debian does not ship, and its bag.h
# includes ROS 2's pluginlib, each package's headers one level down: the library is found by
# name, those headers by the directories that hold them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ROSCPP REQUIRED IMPORTED_TARGET roscpp_serialization rostime cpp_common roslz4)
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
set(ROSBAG_HEADER_DIRS ${ROSBAG_INCLUDE_DIR})
foreach(header pluginlib/class_loader.hpp class_loader/class_loader.hpp rcutils/types.h rcpputils/filesystem_helper.hpp
        ament_index_cpp/get_package_prefix.hpp)
  string(REGEX REPLACE "/.*" "" package ${header})
  string(MAKE_C_IDENTIFIER ${header} var)
  find_path(ROSBAG_${var} ${header} PATH_SUFFIXES ${package} REQUIRED)
  list(APPEND ROSBAG_HEADER_DIRS ${ROSBAG_${var}})
endforeach()
find_library(ROSBAG_STORAGE_LIBRARY rosbag_storage REQUIRED)
find_library(CONSOLE_BRIDGE_LIBRARY console_bridge REQUIRED)
add_library(colibri_rosbags src/bag.cpp)
add_library(colibri::rosbags ALIAS colibri_rosbags)
target_include_directories(colibri_rosbags PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(colibri_rosbags SYSTEM PRIVATE ${ROSBAG_HEADER_DIRS})
target_link_libraries(colibri_rosbags PUBLIC colibri::core PRIVATE ${ROSBAG_STORAGE_LIBRARY} ${CONSOLE_BRIDGE_LIBRARY} PkgConfig::ROSCPP)
colibri_target_defaults(colibri_rosbags)
