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
