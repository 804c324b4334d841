cmake_minimum_required(VERSION 3.25)
project(CubePlan VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Trajectory planning for cubesat proximity operations")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(CUBEPLAN_BUILD_TESTS "Build the tests" ON)
option(CUBEPLAN_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(CUBEPLAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CUBEPLAN_WERROR "Treat warnings as errors" OFF)
option(CUBEPLAN_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(CUBEPLAN_TSAN "Build with ThreadSanitizer" OFF)

# Links with lld (Debian's `lld`, installed by packaging/install-deps.sh) when the compiler
# can use it: the executables carry large debug sections (up to 270 MB with -g), and lld
# links the desktop application's test in a quarter of GNU ld's CPU time
# (docs/reliability.md, "CI"). Without lld the system linker is used.
include(CheckLinkerFlag)
check_linker_flag(CXX -fuse-ld=lld CUBEPLAN_HAVE_LLD)
if(CUBEPLAN_HAVE_LLD)
  add_link_options(-fuse-ld=lld)
endif()

add_library(cubeplan_warnings INTERFACE)
target_compile_options(cubeplan_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(CUBEPLAN_WERROR)
  target_compile_options(cubeplan_warnings INTERFACE -Werror)
endif()
if(CUBEPLAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CUBEPLAN_TSAN)
  if(CUBEPLAN_SANITIZE OR CUBEPLAN_FUZZ)
    message(FATAL_ERROR "CUBEPLAN_TSAN cannot be combined with AddressSanitizer: use --preset tsan")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# The fuzz build instruments every library for libFuzzer and the sanitizers and builds
# only the Qt-free rooms (planner, scene, testbed) and the fuzz targets (tests/fuzz).
if(CUBEPLAN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CUBEPLAN_FUZZ needs clang (libFuzzer): configure with --preset fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(assimp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
# OMPL (Debian's libompl-dev 1.5) for the planner's geometric seeding (RRT*). Its
# omplConfig.cmake only sets variables (no imported target), and its OMPL_LIBRARIES also
# lists Boost .so files that only Boost's own -dev packages ship, and "ode": libompl.so
# records its own run-time dependencies, so the target below links it alone.
find_package(ompl 1.5 REQUIRED)
find_library(CUBEPLAN_OMPL_LIBRARY NAMES ompl PATHS ${OMPL_LIBRARY_DIR} NO_DEFAULT_PATH REQUIRED)
add_library(cubeplan_ompl INTERFACE IMPORTED)
target_include_directories(cubeplan_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIR})
target_link_libraries(cubeplan_ompl INTERFACE ${CUBEPLAN_OMPL_LIBRARY})
# The testbed room (testbed/): OpenCV for calibration and the LED pose estimation, MRPT's
# comms and poses for the vehicle link and the table poses, libcrypto for the link's HMAC,
# yaml-cpp to read camera files (OpenCV's own YAML parser hangs on crafted input).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
find_package(mrpt-comms REQUIRED)
find_package(mrpt-poses REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(ZLIB REQUIRED)  # crc32 of the vehicle link's frames
find_package(yaml-cpp 0.7 REQUIRED)
add_subdirectory(planner)
add_subdirectory(scene)
add_subdirectory(testbed)
if(CUBEPLAN_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# The faces (widgets/, the desktop application, the plots the command line writes).
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets Charts Svg Test)
add_subdirectory(widgets)
add_subdirectory(app)

if(CUBEPLAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(CUBEPLAN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

add_subdirectory(packaging)
