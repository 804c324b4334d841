# The engine: Eigen and the standard library (no Qt, no FCL); OMPL privately, for the
# geometric seeding of the optimizer (geometric_seed.cpp; OMPL stays out of its headers).
file(GLOB CUBEPLAN_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cubeplan_planner STATIC ${CUBEPLAN_PLANNER_SOURCES})
add_library(cubeplan::planner ALIAS cubeplan_planner)
target_include_directories(cubeplan_planner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cubeplan_planner PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE cubeplan_warnings cubeplan_ompl)
