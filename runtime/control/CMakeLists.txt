# colibri::control: the inverse-dynamics controller of eq. (12) and its delay compensation.
add_library(colibri_control src/controller.cpp)
add_library(colibri::control ALIAS colibri_control)
target_include_directories(colibri_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_control PUBLIC colibri::missions colibri::core)
colibri_target_defaults(colibri_control)
