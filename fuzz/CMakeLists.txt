# libFuzzer targets (clang only; fuzz/run.sh builds and runs them): the navdata decoder, PaVE
# reassembly and the AT command parser, with AddressSanitizer and UndefinedBehaviorSanitizer.
foreach(target navdata pave at)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE colibri::ardrone colibri::core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  colibri_target_defaults(fuzz_${target})
endforeach()
