# libFuzzer targets, one per input surface (cmake --preset fuzz && cmake --build --preset
# fuzz). The top-level CMakeLists instruments every library with
# -fsanitize=fuzzer-no-link,address,undefined in this build; each target adds the fuzzer's
# main. Seeds: corpus/<surface>/ (see corpus/README.md). Run one, e.g.
#   build-fuzz/tests/fuzz/fuzz_scenario -runs=1000000 tests/fuzz/corpus/scenario
function(cubeplan_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN} cubeplan_warnings)
endfunction()

cubeplan_fuzz_target(fuzz_scenario cubeplan::scene)
cubeplan_fuzz_target(fuzz_mesh cubeplan::scene)
cubeplan_fuzz_target(fuzz_commands_csv cubeplan::planner cubeplan::testbed)
cubeplan_fuzz_target(fuzz_trajectory_csv cubeplan::planner)
cubeplan_fuzz_target(fuzz_ccsds cubeplan::planner)
cubeplan_fuzz_target(fuzz_calibration_yaml cubeplan::testbed)
cubeplan_fuzz_target(fuzz_leds cubeplan::testbed)
cubeplan_fuzz_target(fuzz_link_frame cubeplan::testbed)
