# Google Benchmark programs; figures and targets in docs/performance.md (bench/run_all.sh runs them all).
function(colibri_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark benchmark::benchmark_main)
  colibri_target_defaults(${name})
endfunction()

colibri_bench(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE colibri::sim colibri::core)

colibri_bench(bench_log bench_log.cpp)
target_link_libraries(bench_log PRIVATE colibri::core)

colibri_bench(bench_ident bench_ident.cpp)
target_link_libraries(bench_ident PRIVATE colibri::ident colibri::sim colibri::core)

colibri_bench(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE colibri::simflight colibri::flight colibri::vision colibri::sim colibri::core opencv_imgproc opencv_calib3d)
target_compile_definitions(bench_runtime PRIVATE COLIBRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

colibri_bench(bench_tuning bench_tuning.cpp)
target_link_libraries(bench_tuning PRIVATE colibri::tuning colibri::core)
target_compile_definitions(bench_tuning PRIVATE COLIBRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

colibri_bench(bench_link bench_link.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(bench_link PRIVATE colibri::flight colibri::view colibri::emulator colibri::ardrone colibri::missions colibri::core
                      PkgConfig::BENCH_HTTPLIB)
target_compile_definitions(bench_link PRIVATE COLIBRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

colibri_bench(bench_import bench_import.cpp)
target_link_libraries(bench_import PRIVATE colibri::rosbags colibri::core)
target_compile_definitions(bench_import PRIVATE COLIBRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
