# colibri::simflight: the in-process simulator behind the flight loop's Link. It joins `flight` and
# `sim`, so that neither the runtime nor the simulator includes the other.
add_library(colibri_simflight src/simulate.cpp)
add_library(colibri::simflight ALIAS colibri_simflight)
target_include_directories(colibri_simflight PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_simflight PUBLIC colibri::flight colibri::sim colibri::missions colibri::core)
colibri_target_defaults(colibri_simflight)
