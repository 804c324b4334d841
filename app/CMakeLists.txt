add_executable(cubeplan-cli cli_main.cpp plan_command.cpp)
target_link_libraries(cubeplan-cli PRIVATE cubeplan::planner cubeplan::scene cubeplan_warnings)
target_compile_definitions(cubeplan-cli PRIVATE CUBEPLAN_VERSION="${PROJECT_VERSION}")
