# colibri::tuning: the filter's covariances tuned over logs, with NLopt, through the runtime's own filter.
find_package(NLopt REQUIRED)
add_library(colibri_tuning src/filter_tuning.cpp src/gain_tuning.cpp src/nlopt_search.cpp)
add_library(colibri::tuning ALIAS colibri_tuning)
target_include_directories(colibri_tuning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_tuning PUBLIC colibri::estimation colibri::core PRIVATE colibri::simflight colibri::flight colibri::missions colibri::sim colibri::control NLopt::nlopt)
colibri_target_defaults(colibri_tuning)
