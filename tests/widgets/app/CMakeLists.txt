# The desktop application: the main window under Xvfb (the scene view needs OpenGL) and
# the `cubeplan` executable's command line.
cubeplan_add_qt_test(app_main_window SOURCES test_main_window.cpp LIBS cubeplan_gui GL)

set(gui_out ${CMAKE_CURRENT_BINARY_DIR}/gui-out)
add_test(NAME gui.cubeplan_version COMMAND cubeplan --version)
set_tests_properties(gui.cubeplan_version PROPERTIES
                     PASS_REGULAR_EXPRESSION "cubeplan ${PROJECT_VERSION}")
add_test(NAME gui.cubeplan_headless
         COMMAND cubeplan --headless reconfiguration-acsz --out ${gui_out}/headless
                 --samples 300 --iterations 6 --seed 3)
set_tests_properties(gui.cubeplan_headless PROPERTIES
                     PASS_REGULAR_EXPRESSION "planned after 6 iterations.*wrote")
add_test(NAME gui.cubeplan_headless_needs_out COMMAND cubeplan --headless reconfiguration-acsz)
set_tests_properties(gui.cubeplan_headless_needs_out PROPERTIES WILL_FAIL TRUE)
add_test(NAME gui.cubeplan_headless_bad_scenario
         COMMAND cubeplan --headless ${PROJECT_SOURCE_DIR}/tests/data/scenarios/malformed.json
                 --out ${gui_out}/bad)
set_tests_properties(gui.cubeplan_headless_bad_scenario PROPERTIES
                     PASS_REGULAR_EXPRESSION "malformed.json:4:38: invalid JSON")
# No display and no --headless: plans headless and says where the report is.
add_test(NAME gui.cubeplan_without_display
         COMMAND cubeplan ${CMAKE_CURRENT_SOURCE_DIR}/open-space.json --out ${gui_out}/no-display
                 --samples 60 --iterations 2)
set_tests_properties(gui.cubeplan_without_display PROPERTIES
                     ENVIRONMENT "DISPLAY=;WAYLAND_DISPLAY=;QT_QPA_PLATFORM="
                     PASS_REGULAR_EXPRESSION
                     "no display.*planned after 2 iterations.*report: .*no-display/plan.json")
