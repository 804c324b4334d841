# Planning widgets: the worker thread (PlannerRunner) and the panels, on the offscreen
# platform (no OpenGL).
cubeplan_add_qt_test(planning_runner SOURCES test_planner_runner.cpp
                     LIBS cubeplan_widgets_planning)
cubeplan_add_qt_test(planning_panels SOURCES test_planning_panels.cpp
                     LIBS cubeplan_widgets_planning)
# The runner's worker thread is one of ThreadSanitizer's subjects (the tsan preset).
set_property(TEST gui.planning_runner APPEND PROPERTY LABELS tsan)
