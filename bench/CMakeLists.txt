file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cubeplan_bench ${sources})
target_link_libraries(cubeplan_bench PRIVATE cubeplan::planner benchmark::benchmark cubeplan_warnings)
if(TARGET cubeplan_testbed)
  target_link_libraries(cubeplan_bench PRIVATE cubeplan::testbed)  # bench_link.cpp
endif()
