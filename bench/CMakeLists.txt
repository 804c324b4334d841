file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cubeplan_bench ${sources})
# The engine's benchmarks and the testbed's (LED pose estimation, link, re-planning).
target_link_libraries(cubeplan_bench PRIVATE cubeplan::planner cubeplan::testbed
                      benchmark::benchmark cubeplan_warnings)
