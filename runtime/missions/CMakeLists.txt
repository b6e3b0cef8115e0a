# colibri::missions: reference trajectories of the paper's experiments and of user mission files.
add_library(colibri_missions src/mission.cpp)
add_library(colibri::missions ALIAS colibri_missions)
target_include_directories(colibri_missions PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_missions PUBLIC colibri::core PRIVATE yaml-cpp)
colibri_target_defaults(colibri_missions)
