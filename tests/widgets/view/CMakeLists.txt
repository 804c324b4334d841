cubeplan_add_qt_test(view SOURCES test_scene_view.cpp LIBS cubeplan_widgets_view GL)
