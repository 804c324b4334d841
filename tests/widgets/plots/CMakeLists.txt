# The plan plots (widgets/plots): series, charts, PNG/SVG rendering; offscreen platform.
cubeplan_add_qt_test(plots SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plots.cpp
                     LIBS cubeplan_widgets_plots)
