# colibri::tuning: the filter's covariances tuned over logs and the gains in closed-loop simulation, with NLopt.
find_package(NLopt REQUIRED)
add_library(colibri_tuning src/filter_tuning.cpp src/gain_tuning.cpp src/nlopt_search.cpp)
add_library(colibri::tuning ALIAS colibri_tuning)
target_include_directories(colibri_tuning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_tuning PUBLIC colibri::flight colibri::estimation colibri::sim colibri::core PRIVATE colibri::simflight colibri::missions colibri::control NLopt::nlopt)
colibri_target_defaults(colibri_tuning)
