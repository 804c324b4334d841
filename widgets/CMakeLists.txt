# Qt widgets (see docs/architecture.md). Sub-rooms, each its own static library:
#   plots/    plan plots (Qt Charts) and their PNG/SVG rendering; also used by the CLI
#   view/     the 3-D scene view (QOpenGLWidget with a small shader renderer)
#   editor/   the mission document, undoable edits, pose/vehicle/environment panels
#   planning/ the planner panel and worker thread, convergence and result plots, playback
#   testbed/  the calibration, camera and testbed (link, monitoring) panels over testbed/
# A sub-room links Qt, cubeplan::scene and cubeplan::planner, and the sub-rooms listed
# after its name (arrows point one way: planning → plots, editor → view).
function(cubeplan_widgets_room room)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.hpp ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.qrc)
  if(NOT sources)
    return()
  endif()
  add_library(cubeplan_widgets_${room} STATIC ${sources})
  add_library(cubeplan::widgets_${room} ALIAS cubeplan_widgets_${room})
  set_target_properties(cubeplan_widgets_${room} PROPERTIES AUTOMOC ON AUTORCC ON)
  target_include_directories(cubeplan_widgets_${room} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(cubeplan_widgets_${room} PUBLIC cubeplan::scene cubeplan::planner
                        Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets Qt6::Charts Qt6::Svg
                        PRIVATE cubeplan_warnings)
  foreach(dep IN LISTS ARGN)
    if(TARGET cubeplan_widgets_${dep})
      target_link_libraries(cubeplan_widgets_${room} PUBLIC cubeplan_widgets_${dep})
    endif()
  endforeach()
endfunction()

cubeplan_widgets_room(plots)
cubeplan_widgets_room(view)
cubeplan_widgets_room(editor view)
cubeplan_widgets_room(planning plots)
cubeplan_widgets_room(testbed view planning)
if(TARGET cubeplan_widgets_testbed)
  target_link_libraries(cubeplan_widgets_testbed PUBLIC cubeplan::testbed)
endif()
