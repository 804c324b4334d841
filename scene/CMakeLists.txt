# The scenario and the world: planner + FCL + assimp + nlohmann_json (no Qt).
file(GLOB CUBEPLAN_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT CUBEPLAN_SCENE_SOURCES)
  return()
endif()
add_library(cubeplan_scene STATIC ${CUBEPLAN_SCENE_SOURCES})
add_library(cubeplan::scene ALIAS cubeplan_scene)
target_include_directories(cubeplan_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cubeplan_scene PUBLIC cubeplan::planner fcl assimp::assimp
                      nlohmann_json::nlohmann_json PRIVATE cubeplan_warnings)
target_compile_definitions(cubeplan_scene PRIVATE
                           CUBEPLAN_SOURCE_RESOURCES="${PROJECT_SOURCE_DIR}/resources")
