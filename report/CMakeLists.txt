# colibri::report: what a person reads after a flight: flight analysis and figures (Tables I and
# II, Figs. 3 and 8-12), the identification report (Fig. 2), the demo's report, and the one
# gnuplot runner. Nothing that flies links it.
add_library(colibri_report src/plot.cpp src/flight_figures.cpp src/flight_report.cpp src/ident_report.cpp src/demo_report.cpp)
add_library(colibri::report ALIAS colibri_report)
target_include_directories(colibri_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(colibri_report PUBLIC colibri::ident colibri::core)
colibri_target_defaults(colibri_report)
