include(GoogleTest)

# Labels: every test carries its room's label (planner, scene, testbed, cli, gui), and
# the planner, scene and command-line suites also `sanitize`, the set the sanitize preset
# builds and runs under AddressSanitizer + UndefinedBehaviorSanitizer
# (docs/reliability.md). The command-line tests get theirs at the end of this directory,
# so a cli.* test added anywhere in this file is labelled.
set(CUBEPLAN_SANITIZE_ROOMS planner scene)
# Left out of the sanitize label, to keep the sanitize stage within CI's time (each takes
# one to four minutes under the sanitizers): the boundary-state flights of the
# polyhedron-gravity built-ins, whose first iteration fills the gravity lattice (the field
# is tested in the planner room, which runs); and the statistical repeats of code other
# sanitized tests run once: ten seeded narrow-slot plans, sixty random trajectories of
# the swept check, the two air-table flights.
set(CUBEPLAN_SANITIZE_SKIP
    "_polyhedron|^NarrowSlot[.]SeededByRrtStar|^SweptCollision[.]SoundOnRandomTrajectories|^AirTable[.].*PlanFliesToTheGoal")
# ThreadSanitizer (the tsan preset) runs the rooms with threads of their own: the
# planner's worker pool, the testbed's calibration and camera-view sessions, the ground
# station and the link; the planner runner's suite adds the label itself.
set(CUBEPLAN_TSAN_ROOMS planner testbed)
function(cubeplan_label_cli_tests)
  get_property(tests DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} PROPERTY TESTS)
  foreach(t IN LISTS tests)
    if(t MATCHES "^cli\\.builtin\\.crater-.*-polyhedron\\.")
      # The two polyhedron-gravity plans (and the checks of their exports, which would pull
      # them in as fixtures) take 600 of the 900 CPU-s the command-line suite needs under
      # the sanitizers: their first iteration fills the gravity lattice. The field and
      # planning in it are in the planner suite, which the sanitizers run.
      set_property(TEST ${t} APPEND PROPERTY LABELS cli)
    elseif(t MATCHES "^cli\\.")
      set_property(TEST ${t} APPEND PROPERTY LABELS cli sanitize)
    endif()
  endforeach()
endfunction()
cmake_language(DEFER CALL cubeplan_label_cli_tests)

# One test executable per room; every TEST() is registered with ctest.
function(cubeplan_add_test_room room)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${room} ${sources})
  target_link_libraries(test_${room} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
                        cubeplan_warnings)
  target_compile_definitions(test_${room} PRIVATE
                             CUBEPLAN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  set(labels ${room})
  if(room IN_LIST CUBEPLAN_SANITIZE_ROOMS)
    list(APPEND labels sanitize)
  endif()
  if(room IN_LIST CUBEPLAN_TSAN_ROOMS)
    list(APPEND labels tsan)
  endif()
  gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60)
  # The labels go on the discovered tests from a script ctest reads after the discovery's
  # own: gtest_discover_tests(PROPERTIES LABELS "a;b") splits the list, so only the first
  # label was set and the sanitize and tsan presets ran none of these suites.
  # Tests matching CUBEPLAN_SANITIZE_SKIP keep their other labels only.
  set(unsanitized ${labels})
  list(REMOVE_ITEM unsanitized sanitize)
  set(script "${CMAKE_CURRENT_BINARY_DIR}/test_${room}_labels.cmake")
  file(GENERATE OUTPUT "${script}" CONTENT "foreach(t IN LISTS test_${room}_TESTS)
  if(t MATCHES \"${CUBEPLAN_SANITIZE_SKIP}\")
    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${unsanitized}\")
  else()
    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")
  endif()
endforeach()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

cubeplan_add_test_room(planner cubeplan::planner)
cubeplan_add_test_room(scene cubeplan::scene)
# The mesh repository's tests run the mesh-import worker program.
add_dependencies(test_scene cubeplan-mesh-import)
target_compile_definitions(test_scene PRIVATE
                           CUBEPLAN_MESH_IMPORT="$<TARGET_FILE:cubeplan-mesh-import>")
if(TARGET cubeplan_testbed)
  # The tests may call OpenCV directly to compare with its own results.
  cubeplan_add_test_room(testbed cubeplan::testbed opencv_core opencv_imgproc opencv_imgcodecs
                         opencv_calib3d)
  # The link's acceptance tests run the simulator program and the command line.
  if(TARGET test_testbed AND TARGET cubeplan-testbed-sim)
    add_dependencies(test_testbed cubeplan-testbed-sim cubeplan-cli)
    target_compile_definitions(test_testbed PRIVATE
                               CUBEPLAN_TESTBED_SIM="$<TARGET_FILE:cubeplan-testbed-sim>"
                               CUBEPLAN_CLI="$<TARGET_FILE:cubeplan-cli>")
  endif()
endif()

# The command line as a user runs it.
add_test(NAME cli.verify_builtin_example COMMAND cubeplan-cli verify)
set_tests_properties(cli.verify_builtin_example PROPERTIES
                     PASS_REGULAR_EXPRESSION "all plans executed open loop follow the plan")
add_test(NAME cli.version COMMAND cubeplan-cli --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "cubeplan-cli ${PROJECT_VERSION}")
add_test(NAME cli.unknown_system_is_invalid_input COMMAND cubeplan-cli verify --system vacc0)
set_tests_properties(cli.unknown_system_is_invalid_input PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.unknown_system_message COMMAND cubeplan-cli verify --system vacc0)
set_tests_properties(cli.unknown_system_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "invalid input: --system: unknown system 'vacc0'")
add_test(NAME cli.nan_horizon_message COMMAND cubeplan-cli verify --horizon nan)
set_tests_properties(cli.nan_horizon_message PROPERTIES
                     PASS_REGULAR_EXPRESSION "invalid input: horizon: must be a finite number")

# cli_case(NAME REGEX ARGS...): runs cubeplan-cli ARGS and expects REGEX in its output.
function(cli_case name regex)
  add_test(NAME cli.${name} COMMAND cubeplan-cli ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
# cli_exit(NAME CODE ARGS...): expects exit code CODE (via cmake -E, which reports it).
function(cli_exit name code)
  add_test(NAME cli.${name}.exit_code
           COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:cubeplan-cli> -DEXPECT=${code}
                   "-DARGS=${ARGN}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
endfunction()

set(bad ${CMAKE_CURRENT_SOURCE_DIR}/data/scenarios)
set(out ${CMAKE_CURRENT_BINARY_DIR}/cli-out)
cli_case(list "reconfiguration-acsz" list)
cli_case(validate_builtin "reconfiguration-acsz: valid \\(5 obstacles" validate reconfiguration-acsz)
cli_case(plan_reconfiguration_acsz "planned after 6 iterations.*wrote" plan reconfiguration-acsz
         --out ${out}/acsz --samples 300 --iterations 6 --seed 3)
cli_case(plan_crater_t10 "planned after 6 iterations.*wrote" plan crater-t10
         --out ${out}/crater-t10 --samples 300 --iterations 6 --seed 3)
cli_case(malformed_json "malformed.json:4:38: invalid JSON" plan ${bad}/malformed.json --out ${out}/x)
cli_case(missing_field "missing-goal.json: goal: required field is missing"
         plan ${bad}/missing-goal.json --out ${out}/x)
cli_case(nan_value "nan-mass.json: vehicle.mass: expected a number, found string \"nan\""
         plan ${bad}/nan-mass.json --out ${out}/x)
cli_case(corrupt_mesh "corrupt-mesh.json: obstacles\\[0\\].mesh: .*Spider_binary_truncated.stl"
         plan ${bad}/corrupt-mesh.json --out ${out}/x)
cli_case(start_inside_obstacle "start-inside.json: start.position: the vehicle at the start intersects obstacle 'block' by 0.25 m"
         plan ${bad}/start-inside.json --out ${out}/x)
cli_case(unreachable_goal "goal.position: .*the goal is unreachable"
         plan ${bad}/goal-inside.json --out ${out}/x)
cli_exit(plan_ok 0 plan reconfiguration-t10 --out ${out}/t10 --samples 200 --iterations 4)
add_test(NAME cli.pwm.plan COMMAND cubeplan-cli plan reconfiguration-t10 --out ${out}/pwm
         --samples 200 --iterations 4 --min-on-time 0.02)
set_tests_properties(cli.pwm.plan PROPERTIES FIXTURES_SETUP plan-pwm)
add_test(NAME cli.pwm.header COMMAND ${CMAKE_COMMAND} -E cat ${out}/pwm/commands.csv)
set_tests_properties(cli.pwm.header PROPERTIES FIXTURES_REQUIRED plan-pwm
                     PASS_REGULAR_EXPRESSION ",t1_on_time,")
add_test(NAME cli.pwm.replay COMMAND cubeplan-cli replay ${out}/pwm)
set_tests_properties(cli.pwm.replay PROPERTIES FIXTURES_REQUIRED plan-pwm
                     PASS_REGULAR_EXPRESSION "goal reached")
cli_exit(pwm_bad_min_on_time 3 plan reconfiguration-t10 --out ${out}/x --min-on-time 0)
cli_exit(malformed_json 3 plan ${bad}/malformed.json --out ${out}/x)
cli_exit(start_inside_obstacle 3 plan ${bad}/start-inside.json --out ${out}/x)
# The polyhedron model needs a closed mesh obstacle.
cli_case(polyhedron_open_mesh "polyhedron-open-mesh.json: environment.body: obstacle 'crater' .*is not a closed surface \\(192 boundary edges\\)"
         validate ${bad}/polyhedron-open-mesh.json)
cli_exit(polyhedron_open_mesh 3 plan ${bad}/polyhedron-open-mesh.json --out ${out}/x)
cli_case(polyhedron_unknown_body "environment.body: names no obstacle \\('rock'\\); expected the name of a mesh obstacle \\(the scenario has none\\)"
         validate ${bad}/polyhedron-unknown-body.json)
cli_exit(unknown_option 2 plan reconfiguration-t10 --out ${out}/x --bogus)

# Every plannable built-in scenario: plan with a small sample count, then execute the
# exported commands open loop (zero-order hold) from the scenario's start state and check
# that the plan starts there (0.1 deg, 1e-5 rad/s) and the vehicle ends within the goal
# tolerances (1 cm, 1 mm/s) at the goal rate (1e-4 rad/s; attitude 0.5 deg where given).
foreach(s reconfiguration-acsz reconfiguration-acsx reconfiguration-t10 reconfiguration-vacco
        crater-acsz crater-t10 crater-acsz-polyhedron crater-t10-polyhedron narrow-slot-t10
        airtable-docking airtable-obstacles)
  add_test(NAME cli.builtin.${s}.plan
           COMMAND cubeplan-cli plan ${s} --out ${out}/builtin-${s} --samples 300
                   --iterations 8 --seed 5)
  set_tests_properties(cli.builtin.${s}.plan PROPERTIES FIXTURES_SETUP plan-${s}
                       PASS_REGULAR_EXPRESSION "planned after 8 iterations")
  add_test(NAME cli.builtin.${s}.replay COMMAND cubeplan-cli replay ${out}/builtin-${s})
  set_tests_properties(cli.builtin.${s}.replay PROPERTIES FIXTURES_REQUIRED plan-${s}
                       PASS_REGULAR_EXPRESSION
                       "starts at the start state.*goal reached.*: at the goal (rate|attitude and rate)")
  cli_exit(builtin.${s}.replay 0 replay ${out}/builtin-${s})
  set_tests_properties(cli.builtin.${s}.replay.exit_code PROPERTIES FIXTURES_REQUIRED plan-${s})
  # The CCSDS files (trajectory.oem, attitude.aem) parse and carry trajectory.csv's rows.
  add_test(NAME cli.builtin.${s}.ccsds COMMAND cubeplan-cli check ${out}/builtin-${s})
  set_tests_properties(cli.builtin.${s}.ccsds PROPERTIES FIXTURES_REQUIRED plan-${s}
                       PASS_REGULAR_EXPRESSION "exports agree")
endforeach()
# A plan that does not start at the scenario's start state (its start rate changed in
# plan.json) fails the replay with exit code 4, naming the mismatch.
add_test(NAME cli.replay_start_mismatch.setup
         COMMAND ${CMAKE_COMMAND} -DSRC=${out}/builtin-reconfiguration-acsz
                 -DDST=${out}/spun-start -P ${CMAKE_CURRENT_SOURCE_DIR}/spin_start.cmake)
set_tests_properties(cli.replay_start_mismatch.setup PROPERTIES
                     FIXTURES_REQUIRED plan-reconfiguration-acsz FIXTURES_SETUP spun-start)
add_test(NAME cli.replay_start_mismatch COMMAND cubeplan-cli replay ${out}/spun-start)
set_tests_properties(cli.replay_start_mismatch PROPERTIES FIXTURES_REQUIRED spun-start
                     PASS_REGULAR_EXPRESSION "rate 1.000e-02 rad/s .*START MISMATCH")
cli_exit(replay_start_mismatch 4 replay ${out}/spun-start)
set_tests_properties(cli.replay_start_mismatch.exit_code PROPERTIES FIXTURES_REQUIRED spun-start)
add_test(NAME cli.ccsds_epoch.plan COMMAND cubeplan-cli plan reconfiguration-t10
         --out ${out}/epoch --samples 200 --iterations 4 --rate 2 --epoch 2024-02-29T23:59:00)
set_tests_properties(cli.ccsds_epoch.plan PROPERTIES FIXTURES_SETUP plan-epoch
                     PASS_REGULAR_EXPRESSION "planned after.*wrote")
add_test(NAME cli.ccsds_epoch.check COMMAND cubeplan-cli check ${out}/epoch)
set_tests_properties(cli.ccsds_epoch.check PROPERTIES FIXTURES_REQUIRED plan-epoch
                     PASS_REGULAR_EXPRESSION
                     "2024-02-29T23:59:00.000000 to 2024-03-01T00:01:00.000000.*exports agree")
cli_case(bad_epoch "invalid input: --epoch: '2000-02-30T00:00:00' is not a CCSDS UTC time tag"
         plan reconfiguration-t10 --out ${out}/x --epoch 2000-02-30T00:00:00)
cli_case(bench_runs_both_settings "paper \\(N = 1000, 11 iterations\\).*3/3|paper \\(N = 1000, 11 iterations\\).*1/1"
         bench --repetitions 1)
# A free horizon: the planner chooses T in [60, 600] s; the exported commands, executed
# open loop over [0, T], reach the goal.
add_test(NAME cli.free_horizon.plan
         COMMAND cubeplan-cli plan ${bad}/free-horizon.json --out ${out}/free-horizon)
set_tests_properties(cli.free_horizon.plan PROPERTIES FIXTURES_SETUP plan-free-horizon
                     PASS_REGULAR_EXPRESSION "T free in \\[60, 600\\] s.*planned after")
add_test(NAME cli.free_horizon.replay COMMAND cubeplan-cli replay ${out}/free-horizon)
set_tests_properties(cli.free_horizon.replay PROPERTIES FIXTURES_REQUIRED plan-free-horizon
                     PASS_REGULAR_EXPRESSION "goal reached")

# Qt Test suites: cubeplan_add_qt_test(NAME SOURCES... LIBS... [GL]). One executable per
# suite; GL suites run under Xvfb (QOpenGLWidget crashes on the offscreen platform),
# the others on the offscreen platform.
function(cubeplan_add_qt_test name)
  cmake_parse_arguments(arg "GL" "" "SOURCES;LIBS" ${ARGN})
  add_executable(qt_${name} ${arg_SOURCES})
  set_target_properties(qt_${name} PROPERTIES AUTOMOC ON)
  target_link_libraries(qt_${name} PRIVATE ${arg_LIBS} Qt6::Test cubeplan_warnings)
  target_compile_definitions(qt_${name} PRIVATE
                             CUBEPLAN_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
  if(arg_GL)
    find_program(XVFB_RUN xvfb-run REQUIRED)
    add_test(NAME gui.${name} COMMAND ${XVFB_RUN} -a -s "-screen 0 1600x1000x24"
             $<TARGET_FILE:qt_${name}>)
    set_tests_properties(gui.${name} PROPERTIES ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1")
  else()
    add_test(NAME gui.${name} COMMAND qt_${name})
    set_tests_properties(gui.${name} PROPERTIES ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
  endif()
  set_property(TEST gui.${name} APPEND PROPERTY LABELS gui)
endfunction()

# Each widgets sub-room registers its suites in tests/widgets/<room>/CMakeLists.txt.
foreach(room plots view editor planning app testbed)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/widgets/${room}/CMakeLists.txt)
    add_subdirectory(widgets/${room})
  endif()
endforeach()

# plots (plots helper)
# `plan` writes the PNG plots beside the plan files (no display needed; 60 samples and 2
# iterations rarely give a feasible plan, exit 5, but the least-violating one is written),
# `--no-plots` skips them, and `bench --study` writes study.csv (one row per run and
# iteration: 2 placements × 2 sample counts × 3 iterations) and study.png.
set(plot_files "plan.json|trajectory.csv|commands.csv|path.png|thrust.png|torque.png|velocity.png|angular_velocity.png|convergence.png")
function(cli_files name dir expect files absent)
  cmake_parse_arguments(arg "" "CSV;CSV_HEADER;CSV_ROWS" "ARGS" ${ARGN})
  add_test(NAME cli.plots.${name}
           COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:cubeplan-cli> "-DARGS=${arg_ARGS}"
                   -DDIR=${dir} -DEXPECT=${expect} -DFILES=${files} -DABSENT=${absent}
                   -DCSV=${arg_CSV} -DCSV_HEADER=${arg_CSV_HEADER} -DCSV_ROWS=${arg_CSV_ROWS}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/widgets/plots/expect_files.cmake)
endfunction()
cli_files(plan_writes_plots ${out}/plots "0|5" "${plot_files}" ""
          ARGS plan reconfiguration-acsz --samples 60 --iterations 2 --threads 2
               --out ${out}/plots)
cli_files(no_plots ${out}/no-plots "0|5" "plan.json|trajectory.csv|commands.csv"
          "path.png|thrust.png|torque.png|velocity.png|angular_velocity.png|convergence.png"
          ARGS plan reconfiguration-acsz --samples 60 --iterations 2 --threads 2 --no-plots
               --out ${out}/no-plots)
cli_files(study ${out}/study "0" "study.csv|study.png" ""
          ARGS bench --study --placements 2 --iterations 3 --samples-list 30,60 --threads 2
               --out ${out}/study
          CSV study.csv CSV_HEADER "^samples,placement,seed,iteration,elapsed_s,best_cost,"
          CSV_ROWS 12)
cli_case(plots.help_documents_no_plots "--no-plots.*bench --study" --help)
cli_case(plots.study_bad_samples_list "invalid input: --samples-list: .*'x'"
         bench --study --samples-list 30,x --out ${out}/x)
cli_exit(plots.bench_study_option_needs_study 2 bench --placements 2)

# calibrate (calib helper): the OpenCV sample's 13 chessboard views (tests/data/calib).
set(calib ${CMAKE_CURRENT_SOURCE_DIR}/data/calib)
file(GLOB calib_images ${calib}/left*.jpg)
cli_case(calibrate_sample
         "RMS reprojection error: 0\\.39[0-9]* px over 13 views.*worst views \\(RMS px\\): left02\\.jpg.*linearity error \\(ROS.*0\\.1[0-9]* px RMS; least straight views: left02\\.jpg.*NOT enough by OpenCV interactive-calibration.*NOT enough by ROS camera_calibration.*wrote .*camera\\.yml, .*camera_info\\.yaml"
         calibrate --board 9x6 --square 0.025 --out ${out}/calib ${calib_images})
cli_case(calibrate_folder_fix_aspect "flags: fix-aspect-ratio.*RMS reprojection error: 0\\.39"
         calibrate --board 9x6 --square 0.025 --flags fix-aspect-ratio --out ${out}/calib-a ${calib})
cli_case(calibrate_missing_image "invalid input: .*left99\\.jpg: missing"
         calibrate --board 9x6 --square 0.025 --out ${out}/x ${calib}/left01.jpg ${calib}/left99.jpg)
cli_exit(calibrate_missing_image 3 calibrate --board 9x6 --square 0.025 --out ${out}/x
         ${calib}/left99.jpg)
cli_case(calibrate_no_board "invalid input: no 7x4 chessboard found in any of the 2 images"
         calibrate --board 7x4 --square 0.025 --out ${out}/x ${calib}/left01.jpg ${calib}/left02.jpg)
cli_exit(calibrate_no_board 3 calibrate --board 7x4 --square 0.025 --out ${out}/x
         ${calib}/left01.jpg)
cli_case(calibrate_bad_board "invalid input: --board: '9by6' is not WxH"
         calibrate --board 9by6 --square 0.025 --out ${out}/x ${calib}/left01.jpg)
cli_exit(calibrate_bad_board 3 calibrate --board 9by6 --square 0.025 --out ${out}/x
         ${calib}/left01.jpg)
cli_case(calibrate_bad_flag "invalid input: --flags: unknown flag 'fix-k9'"
         calibrate --board 9x6 --square 0.025 --flags fix-k9 --out ${out}/x ${calib}/left01.jpg)
cli_exit(calibrate_unknown_option 2 calibrate --board 9x6 --square 0.025 --bogus --out ${out}/x
         ${calib}/left01.jpg)
cli_case(calibrate_help "calibrate --board WxH --square S --out DIR" --help)
# usability (issue 12): the command line a new user meets.
# validate runs plan's start/goal check (exit 3), naming the file, the obstacle and the
# depth, for a sphere, a box and a mesh.
cli_case(validate_goal_inside
         "goal-inside.json: goal.position: the vehicle at the goal intersects obstacle 'ball' by 0\\.[0-9]+ m: the goal is unreachable"
         validate ${bad}/goal-inside.json)
cli_exit(validate_goal_inside 3 validate ${bad}/goal-inside.json)
cli_exit(validate_start_inside 3 validate ${bad}/start-inside.json)
cli_case(validate_goal_inside_mesh
         "goal-inside-mesh.json: goal.position: the vehicle at the goal intersects obstacle 'crater' by"
         validate ${bad}/goal-inside-mesh.json)
cli_exit(validate_goal_inside_mesh 3 validate ${bad}/goal-inside-mesh.json)
# plan refuses before the iteration table starts.
cli_case(plan_goal_inside_names_file_obstacle_depth
         "goal-inside.json: goal.position: the vehicle at the goal intersects obstacle 'ball' by"
         plan ${bad}/goal-inside.json --out ${out}/x)
set_tests_properties(cli.plan_goal_inside_names_file_obstacle_depth PROPERTIES
                     FAIL_REGULAR_EXPRESSION "best cost")
# check at real scale: a plan 4 km from the origin.
add_test(NAME cli.far_from_origin.plan
         COMMAND cubeplan-cli plan ${bad}/far-from-origin.json --out ${out}/far --no-plots)
set_tests_properties(cli.far_from_origin.plan PROPERTIES FIXTURES_SETUP plan-far
                     PASS_REGULAR_EXPRESSION "planned after")
add_test(NAME cli.far_from_origin.check COMMAND cubeplan-cli check ${out}/far)
set_tests_properties(cli.far_from_origin.check PROPERTIES FIXTURES_REQUIRED plan-far
                     PASS_REGULAR_EXPRESSION "exports agree")
add_test(NAME cli.far_from_origin.replay COMMAND cubeplan-cli replay ${out}/far)
set_tests_properties(cli.far_from_origin.replay PROPERTIES FIXTURES_REQUIRED plan-far
                     PASS_REGULAR_EXPRESSION "goal reached")
# replay and check refuse a folder whose plan.json status is not "planned" (exit 5 of
# plan: a speed bound no 1 m move in 120 s can keep).
add_test(NAME cli.infeasible.plan
         COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:cubeplan-cli> -DEXPECT=5
                 "-DARGS=plan;${bad}/infeasible.json;--out;${out}/infeasible;--no-plots"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
set_tests_properties(cli.infeasible.plan PROPERTIES FIXTURES_SETUP plan-infeasible)
foreach(command replay check)
  add_test(NAME cli.infeasible.${command} COMMAND cubeplan-cli ${command} ${out}/infeasible)
  set_tests_properties(cli.infeasible.${command} PROPERTIES FIXTURES_REQUIRED plan-infeasible
                       PASS_REGULAR_EXPRESSION "plan.json: status: is 'no_feasible_plan', not 'planned'"
                       FAIL_REGULAR_EXPRESSION "goal reached|exports agree")
  add_test(NAME cli.infeasible.${command}.exit_code
           COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:cubeplan-cli> -DEXPECT=3
                   "-DARGS=${command};${out}/infeasible"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(cli.infeasible.${command}.exit_code PROPERTIES
                       FIXTURES_REQUIRED plan-infeasible)
endforeach()
# The paper's figures only beside the paper's examples.
cli_case(paper_figures_for_the_paper_example "delta-V .* \\(the paper, ACS\\+Z reconfiguration"
         plan reconfiguration-acsz --out ${out}/paper --samples 100 --iterations 2 --no-plots)
add_test(NAME cli.no_paper_figures_for_t10
         COMMAND cubeplan-cli plan reconfiguration-t10 --out ${out}/t10-figures --samples 100
                 --iterations 2 --no-plots)
set_tests_properties(cli.no_paper_figures_for_t10 PROPERTIES
                     PASS_REGULAR_EXPRESSION "delta-V" FAIL_REGULAR_EXPRESSION "paper")
# The air table: bad planar input names the field (exit 3); the closed loop against the
# simulated puck meets the acceptance figures for one offset seed.
cli_exit(airtable_nonplanar 3 plan ${bad}/airtable-nonplanar.json --out ${out}/x)
cli_case(airtable_nonplanar_message "start.orientation: not planar" plan
         ${bad}/airtable-nonplanar.json --out ${out}/x)
cli_exit(airtable_bad_layout 3 plan ${bad}/airtable-bad-layout.json --out ${out}/x)
cli_case(airtable_bad_layout_message "vehicle.thrusters: the layout .ACS.Z. cannot control x, y and θ"
         plan ${bad}/airtable-bad-layout.json --out ${out}/x)
cli_exit(airtable_goal_off_table 3 plan ${bad}/airtable-goal-off-table.json --out ${out}/x)
cli_case(airtable_goal_off_table_message "goal.position: outside the air table" plan
         ${bad}/airtable-goal-off-table.json --out ${out}/x)
cli_exit(testbed_run_needs_sim 2 testbed run airtable-docking --out ${out}/x)
cli_case(testbed_run_docking "docked.*acceptance met" testbed run airtable-docking --sim --seed 3
         --offset-pos 0.1 --offset-deg 20 --out ${out}/testbed-docking)
# link (link helper): `testbed fly` on the command line; the flights themselves are in
# tests/testbed/test_link_acceptance.cpp (against cubeplan-testbed-sim).
cli_exit(testbed_fly_needs_connect 2 testbed fly ${out}/x)
cli_case(testbed_fly_bad_address "invalid input: --connect: 'nowhere' is not HOST:PORT"
         testbed fly ${CMAKE_CURRENT_SOURCE_DIR}/data/link --connect nowhere)
cli_case(testbed_fly_refused "127.0.0.1:1: cannot connect"
         testbed fly ${CMAKE_CURRENT_SOURCE_DIR}/data/link --connect 127.0.0.1:1)
cli_case(help_documents_testbed_fly "testbed fly DIR --connect HOST:PORT" --help)
# vpe (LED pose estimation): rendered frames of tests/data/vpe (written by this project's
# renderer: the trial camera and patterns, chaser at 1 m; frame2 with 2 spurious blobs).
set(vpe ${CMAKE_CURRENT_SOURCE_DIR}/data/vpe)
cli_case(vpe.poses "frame2.png: chaser at \\(0.0[67][0-9]*, -0.030[0-9]*, 0.99[0-9]*\\) m.*black.png: chaser: no pose \\(black image.*wrote"
         vpe --camera ${vpe}/camera.yml --leds ${vpe}/leds.json --out ${out}/vpe/poses.csv
         ${vpe}/frame0.png ${vpe}/frame1.png ${vpe}/frame2.png ${vpe}/black.png)
cli_exit(vpe.missing_camera 3 vpe --camera ${vpe}/missing.yml --leds ${vpe}/leds.json
         --out ${out}/vpe/x.csv ${vpe}/frame0.png)
cli_exit(vpe.no_images 2 vpe --camera ${vpe}/camera.yml --leds ${vpe}/leds.json --out ${out}/vpe/x.csv)
