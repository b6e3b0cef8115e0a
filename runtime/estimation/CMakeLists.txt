# colibri::estimation: the paper's Kalman filter (section III-A) with gating and late-fix fusion.
add_library(colibri_estimation src/estimator.cpp src/filter.cpp src/heading_bias.cpp)
add_library(colibri::estimation ALIAS colibri_estimation)
target_include_directories(colibri_estimation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_estimation PUBLIC colibri::core)
colibri_target_defaults(colibri_estimation)
