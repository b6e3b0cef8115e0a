# The test suite: GoogleTest, one executable per library, registered with CTest.
include(GoogleTest)

# Real AR.Drone captures live beside the checkout; tests that need them skip (and say so) without them.
set(COLIBRI_FIXTURES_DIR "${PROJECT_SOURCE_DIR}/../shared/fixtures" CACHE PATH "Third-party AR.Drone captures")

# colibri_test(name sources... [LABELS label...])
function(colibri_test name)
  cmake_parse_arguments(T "" "" "LABELS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    COLIBRI_FIXTURES_DIR="${COLIBRI_FIXTURES_DIR}"
    COLIBRI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COLIBRI_BINARY="$<TARGET_FILE:colibri>")
  colibri_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS "${T_LABELS}")
endfunction()

colibri_test(test_core test_model.cpp test_angles.cpp test_flight_log.cpp test_ring.cpp)
target_link_libraries(test_core PRIVATE colibri::core yaml-cpp)
add_dependencies(test_core colibri)

# The parameter file whole: core's sections and the simulator's, which core carries as YAML.
colibri_test(test_params test_params.cpp)
target_link_libraries(test_params PRIVATE colibri::sim colibri::core yaml-cpp)
add_dependencies(test_params colibri)

colibri_test(test_sim test_plant.cpp test_sensors.cpp test_render.cpp test_excite.cpp test_model_error.cpp)
target_link_libraries(test_sim PRIVATE colibri::sim colibri::core opencv_imgproc opencv_calib3d)

colibri_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE colibri::core colibri::apps)
add_dependencies(test_cli colibri)

# Identification round trips fit 180 s flights; under the sanitizers they would take most of the
# CI budget, so the sanitizer pass runs the rest of the suite (run.sh: ctest -LE no-sanitizer).
colibri_test(test_ident test_ident.cpp LABELS no-sanitizer)
target_link_libraries(test_ident PRIVATE colibri::ident colibri::sim colibri::core)

colibri_test(test_runtime test_filter.cpp test_control.cpp test_missions.cpp)
target_link_libraries(test_runtime PRIVATE colibri::estimation colibri::control colibri::missions colibri::core)

# The paper's experiments flown through the whole runtime with rendered images: minutes under the
# sanitizers, so (like identification) only in the plain build.
colibri_test(test_stages test_stages.cpp)
target_link_libraries(test_stages PRIVATE colibri::simflight colibri::flight colibri::estimation colibri::missions colibri::core)
colibri_test(test_flight test_flight.cpp LABELS no-sanitizer)
target_link_libraries(test_flight PRIVATE colibri::report colibri::simflight colibri::flight colibri::missions colibri::sim colibri::core)

# Identification flights through the whole runtime, then identified: plain build only.
colibri_test(test_fly_excite test_fly_excite.cpp LABELS no-sanitizer)
target_link_libraries(test_fly_excite PRIVATE colibri::ident colibri::simflight colibri::emulator colibri::ardrone colibri::flight colibri::missions colibri::core)

colibri_test(test_vision test_vision.cpp)
target_link_libraries(test_vision PRIVATE colibri::vision colibri::sim colibri::core opencv_imgproc)
colibri_test(test_camera_calibration test_camera_calibration.cpp)
target_link_libraries(test_camera_calibration PRIVATE colibri::vision colibri::sim colibri::core opencv_imgcodecs)
add_dependencies(test_camera_calibration colibri)

# Tuning replays minutes of flight hundreds of times: plain build only.
colibri_test(test_tuning test_tuning.cpp LABELS no-sanitizer)
target_link_libraries(test_tuning PRIVATE colibri::tuning colibri::simflight colibri::flight colibri::missions colibri::core)

colibri_test(test_ardrone test_ardrone.cpp)
target_link_libraries(test_ardrone PRIVATE colibri::ardrone colibri::core)

# Identification is instrumented-slow only on long logs; these are short.
colibri_test(test_capture test_capture.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_PCAP REQUIRED IMPORTED_TARGET libpcap)
target_link_libraries(test_capture PRIVATE colibri::capture colibri::ardrone colibri::ident colibri::core PkgConfig::TEST_PCAP)

# Real-time flights over loopback sockets: too slow for the sanitizers' instrumentation to keep up.
colibri_test(test_emulator test_emulator.cpp LABELS no-sanitizer)
target_link_libraries(test_emulator PRIVATE colibri::emulator colibri::ardrone colibri::flight colibri::missions colibri::core opencv_imgcodecs)
add_dependencies(test_emulator colibri)

# A colibri fly killed with SIGKILL against colibri emulate: real time, two processes.
colibri_test(test_kill test_kill.cpp LABELS no-sanitizer)
target_link_libraries(test_kill PRIVATE colibri::emulator colibri::ardrone colibri::flight colibri::core)
add_dependencies(test_kill colibri)

# Two minutes of the soak (bench/soak.sh; an hour outside CI), in lockstep and in real time: memory,
# descriptors and queues must not grow. Its ports lie above every test's (tests/emulator_helpers.hpp,
# port_base).
add_test(NAME Soak.TwoMinutesInLockstepWithLinkFaultsGrowNoMemoryDescriptorsOrQueues
         COMMAND ${PROJECT_SOURCE_DIR}/bench/soak.sh 120 $<TARGET_FILE:colibri>)
set_tests_properties(Soak.TwoMinutesInLockstepWithLinkFaultsGrowNoMemoryDescriptorsOrQueues PROPERTIES
                     LABELS no-sanitizer TIMEOUT 400 ENVIRONMENT "GAUGES_EVERY=10;PORT_BASE=61554")
add_test(NAME Soak.TwoMinutesInRealTimeWithLinkFaultsGrowNoMemoryDescriptorsOrQueues
         COMMAND ${PROJECT_SOURCE_DIR}/bench/soak.sh 120 $<TARGET_FILE:colibri>)
set_tests_properties(Soak.TwoMinutesInRealTimeWithLinkFaultsGrowNoMemoryDescriptorsOrQueues PROPERTIES
                     LABELS no-sanitizer TIMEOUT 400 ENVIRONMENT "REALTIME=1;GAUGES_EVERY=10;PORT_BASE=61574")
# The main job as the README runs it (about 90 s): plain build only.
colibri_test(test_demo test_demo.cpp LABELS no-sanitizer)
add_dependencies(test_demo colibri)

# Lockstep flights over loopback: no wall clock, so the sanitizers may slow them down.
colibri_test(test_lockstep test_lockstep.cpp)
target_link_libraries(test_lockstep PRIVATE colibri::emulator colibri::ardrone colibri::flight colibri::missions colibri::core)
colibri_test(test_video_vision test_video_vision.cpp)
target_link_libraries(test_video_vision PRIVATE colibri::ardrone colibri::sim colibri::vision colibri::missions colibri::core opencv_imgproc opencv_imgcodecs)
add_dependencies(test_video_vision colibri)

colibri_test(test_importers test_importers.cpp)
pkg_check_modules(TEST_MATIO REQUIRED IMPORTED_TARGET matio)
target_link_libraries(test_importers PRIVATE colibri::importers colibri::core PkgConfig::TEST_MATIO)
add_dependencies(test_importers colibri)

colibri_test(test_rosbags test_rosbags.cpp)
target_link_libraries(test_rosbags PRIVATE colibri::rosbags colibri::core)
add_dependencies(test_rosbags colibri)

colibri_test(test_real_data test_real_data.cpp LABELS no-sanitizer)
target_link_libraries(test_real_data PRIVATE colibri::ident colibri::tuning colibri::importers colibri::core)
add_dependencies(test_real_data colibri)

colibri_test(test_calibration test_calibration.cpp)
target_link_libraries(test_calibration PRIVATE colibri::calibration colibri::importers colibri::sim colibri::core)

# The live view: its server, a page that stops reading, a lockstep flight watched.
colibri_test(test_view test_view.cpp)
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(test_view PRIVATE colibri::view colibri::emulator colibri::ardrone colibri::flight colibri::missions colibri::core
                      PkgConfig::TEST_HTTPLIB nlohmann_json::nlohmann_json)
add_dependencies(test_view colibri)

# The live view in Debian's Chromium, headless, driven by playwright-core (tests/browser/view_test.mjs):
# a rendered circle seen at 10 s, and the Land button landing a lockstep flight over the protocol.
# Real time, about 30 s; its screenshots stay in test-artifacts/ of the build tree.
find_program(COLIBRI_NODE node REQUIRED)
add_test(NAME View.InHeadlessChromiumTheCircleIsSeenAsFlownAndLandLandsAFlight
         COMMAND ${COLIBRI_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/view_test.mjs $<TARGET_FILE:colibri>
                 ${CMAKE_BINARY_DIR}/test-artifacts 62554)
set_tests_properties(View.InHeadlessChromiumTheCircleIsSeenAsFlownAndLandLandsAFlight PROPERTIES
                     LABELS no-sanitizer TIMEOUT 300 ENVIRONMENT "COLIBRI_NPM_MODULES=${COLIBRI_NPM_MODULES}")
