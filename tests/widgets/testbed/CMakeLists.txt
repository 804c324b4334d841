# Testbed widgets on the offscreen platform.
if(TARGET cubeplan_widgets_testbed)
  cubeplan_add_qt_test(testbed_calibration_panel SOURCES test_calibration_panel.cpp
                       LIBS cubeplan_widgets_testbed)
endif()
# The Testbed dock against an in-process vehicle server on 127.0.0.1 (offscreen).
if(TARGET cubeplan_widgets_testbed)
  cubeplan_add_qt_test(testbed_dock SOURCES test_testbed_dock.cpp LIBS cubeplan_widgets_testbed)
endif()
# The camera view dock on the renderer (offscreen).
if(TARGET cubeplan_widgets_testbed)
  cubeplan_add_qt_test(testbed_camera_view_dock SOURCES test_camera_view_dock.cpp
                       LIBS cubeplan_widgets_testbed)
endif()
