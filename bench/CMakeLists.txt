file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cubeplan_bench ${sources})
# The engine's benchmarks (with the scene's polyhedron field) and the testbed's (LED pose
# estimation, link, re-planning).
target_link_libraries(cubeplan_bench PRIVATE cubeplan::planner cubeplan::scene cubeplan::testbed
                      benchmark::benchmark cubeplan_warnings)
