# The air-table testbed (Qt-free): camera calibration and LED pose estimation (OpenCV),
# the vehicle link (MRPT comms, libcrypto), camera files (yaml-cpp), the simulated puck and
# real-time re-planning. Uses planner and scene; OpenCV, MRPT and yaml-cpp appear in no
# other room.
file(GLOB CUBEPLAN_TESTBED_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT CUBEPLAN_TESTBED_SOURCES)
  return()
endif()
add_library(cubeplan_testbed STATIC ${CUBEPLAN_TESTBED_SOURCES})
add_library(cubeplan::testbed ALIAS cubeplan_testbed)
target_include_directories(cubeplan_testbed PUBLIC ${PROJECT_SOURCE_DIR})
# OpenCV: only the modules used (core, imgproc, imgcodecs, calib3d, videoio).
target_link_libraries(cubeplan_testbed PUBLIC cubeplan::scene cubeplan::planner
                      PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
                      opencv_videoio mrpt::comms mrpt::poses OpenSSL::Crypto ZLIB::ZLIB yaml-cpp
                      Threads::Threads cubeplan_warnings)
target_include_directories(cubeplan_testbed SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
