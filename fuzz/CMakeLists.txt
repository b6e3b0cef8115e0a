# libFuzzer targets (clang only; fuzz/run.sh builds and runs them), with AddressSanitizer and
# UndefinedBehaviorSanitizer: what comes over the wire (the navdata decoder, PaVE reassembly, the
# AT command parser) and what people type and load (parameter files, mission files, flight logs,
# captures, other tools' tables, MATLAB files and ROS bags).
function(colibri_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  colibri_target_defaults(fuzz_${name})
endfunction()
colibri_fuzz_target(navdata colibri::ardrone colibri::core)
colibri_fuzz_target(pave colibri::ardrone colibri::core)
colibri_fuzz_target(at colibri::ardrone colibri::core)
colibri_fuzz_target(params colibri::sim colibri::core)
colibri_fuzz_target(mission colibri::missions colibri::core)
colibri_fuzz_target(log colibri::core)
colibri_fuzz_target(pcap colibri::capture colibri::core)
colibri_fuzz_target(import colibri::importers colibri::core)
target_compile_definitions(fuzz_import PRIVATE COLIBRI_PULSE_MAP="${PROJECT_SOURCE_DIR}/datasets/maps/neroufv_pulse.yaml")
colibri_fuzz_target(mat colibri::importers colibri::core)
colibri_fuzz_target(bag colibri::rosbags colibri::core)
# The file fuzz_mat's corpus starts from, written with matio.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZ_MATIO REQUIRED IMPORTED_TARGET matio)
add_executable(mat_seed mat_seed.cpp)
target_link_libraries(mat_seed PRIVATE PkgConfig::FUZZ_MATIO)
