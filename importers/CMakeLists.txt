# colibri::importers: other tools' logs (CSV tables under a column map) into flight logs.
add_library(colibri_importers
  src/align.cpp
  src/map.cpp
  src/table.cpp)
add_library(colibri::importers ALIAS colibri_importers)
target_include_directories(colibri_importers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_importers PUBLIC colibri::core)
colibri_target_defaults(colibri_importers)
