# colibri::importers: other tools' logs (CSV tables and MATLAB files under a column map) into flight logs.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
add_library(colibri_importers
  src/align.cpp
  src/map.cpp
  src/mat.cpp
  src/table.cpp)
add_library(colibri::importers ALIAS colibri_importers)
target_include_directories(colibri_importers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_importers PUBLIC colibri::core PRIVATE PkgConfig::MATIO)
colibri_target_defaults(colibri_importers)
