include(GoogleTest)

# One test executable per room; every TEST() is registered with ctest.
function(cubeplan_add_test_room room)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${room} ${sources})
  target_link_libraries(test_${room} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
                        cubeplan_warnings)
  target_compile_definitions(test_${room} PRIVATE
                             CUBEPLAN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60)
endfunction()

cubeplan_add_test_room(planner cubeplan::planner)
cubeplan_add_test_room(scene cubeplan::scene)

# The command line as a user runs it.
add_test(NAME cli.verify_builtin_example COMMAND cubeplan-cli verify)
set_tests_properties(cli.verify_builtin_example PROPERTIES
                     PASS_REGULAR_EXPRESSION "all plans executed open loop follow the plan")
add_test(NAME cli.version COMMAND cubeplan-cli --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "cubeplan-cli ${PROJECT_VERSION}")
add_test(NAME cli.unknown_system_is_invalid_input COMMAND cubeplan-cli verify --system vacc0)
set_tests_properties(cli.unknown_system_is_invalid_input PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.unknown_system_message COMMAND cubeplan-cli verify --system vacc0)
set_tests_properties(cli.unknown_system_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "invalid input: --system: unknown system 'vacc0'")
add_test(NAME cli.nan_horizon_message COMMAND cubeplan-cli verify --horizon nan)
set_tests_properties(cli.nan_horizon_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "invalid input: horizon: must be a finite number")
