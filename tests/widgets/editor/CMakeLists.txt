# The mission editor (document, undo, panels, mesh import), on the offscreen platform.
cubeplan_add_qt_test(editor SOURCES test_editor.cpp LIBS cubeplan_widgets_editor)
