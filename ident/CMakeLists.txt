# colibri::ident: identification of K1..K8 and the input delays from flight logs (Ceres).
find_package(Ceres REQUIRED)
add_library(colibri_ident src/identify.cpp src/segments.cpp src/window_fitter.cpp src/delay_search.cpp src/evaluate.cpp)
add_library(colibri::ident ALIAS colibri_ident)
target_include_directories(colibri_ident PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_ident PUBLIC colibri::core PRIVATE Ceres::ceres)
colibri_target_defaults(colibri_ident)
