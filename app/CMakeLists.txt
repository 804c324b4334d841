# What `plan` writes (plan.json, CSV, CCSDS, plots) and the other commands, shared by
# cubeplan-cli and the desktop application (--headless, File > Export > Plan Folder).
# One source per command family: plan_command.cpp, and the testbed's *_command.cpp.
file(GLOB CUBEPLAN_APP_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cpp)
add_library(cubeplan_app_commands STATIC ${CUBEPLAN_APP_COMMAND_SOURCES})
target_include_directories(cubeplan_app_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cubeplan_app_commands PUBLIC cubeplan::planner cubeplan::scene
                      cubeplan_widgets_plots PRIVATE cubeplan_warnings)
if(TARGET cubeplan_testbed)
  target_link_libraries(cubeplan_app_commands PUBLIC cubeplan::testbed)
endif()
target_compile_definitions(cubeplan_app_commands PRIVATE CUBEPLAN_VERSION="${PROJECT_VERSION}")

add_executable(cubeplan-cli cli_main.cpp)
target_link_libraries(cubeplan-cli PRIVATE cubeplan_app_commands cubeplan_warnings)
target_compile_definitions(cubeplan-cli PRIVATE CUBEPLAN_VERSION="${PROJECT_VERSION}")

# Imports one mesh file in a process of its own for the desktop application.
add_executable(cubeplan-mesh-import mesh_import_main.cpp)
target_link_libraries(cubeplan-mesh-import PRIVATE cubeplan::scene cubeplan_warnings)

# The desktop application: app/gui (main window, settings) over the widgets rooms.
file(GLOB CUBEPLAN_GUI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gui/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/gui/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/gui/*.qrc)
if(CUBEPLAN_GUI_SOURCES)
  list(FILTER CUBEPLAN_GUI_SOURCES EXCLUDE REGEX "/gui/main\\.cpp$")
  add_library(cubeplan_gui STATIC ${CUBEPLAN_GUI_SOURCES})
  set_target_properties(cubeplan_gui PROPERTIES AUTOMOC ON AUTORCC ON)
  target_include_directories(cubeplan_gui PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(cubeplan_gui PUBLIC cubeplan_app_commands cubeplan::scene
                        cubeplan::planner Qt6::Widgets PRIVATE cubeplan_warnings)
  foreach(room plots view editor planning testbed)
    if(TARGET cubeplan_widgets_${room})
      target_link_libraries(cubeplan_gui PUBLIC cubeplan_widgets_${room})
    endif()
  endforeach()
  # --headless runs the command line's plan code path (cubeplan::app::runPlan).
  add_executable(cubeplan gui/main.cpp)
  target_link_libraries(cubeplan PRIVATE cubeplan_gui cubeplan_warnings)
  add_dependencies(cubeplan cubeplan-mesh-import)
  target_compile_definitions(cubeplan_gui PUBLIC CUBEPLAN_VERSION="${PROJECT_VERSION}")
endif()

# The simulated air-table vehicles behind the link server (testbed/vehicle_link).
if(TARGET cubeplan_testbed)
  add_executable(cubeplan-testbed-sim testbed_sim_main.cpp)
  target_link_libraries(cubeplan-testbed-sim PRIVATE cubeplan::testbed cubeplan_warnings)
endif()
