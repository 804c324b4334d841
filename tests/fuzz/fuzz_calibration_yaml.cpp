// libFuzzer target: a camera file in either format (OpenCV FileStorage YAML or ROS
// camera_info) as `vpe`, the calibration panel and the camera view read it
// (testbed::parseCameraFile).
//
// Expected rejections are CameraFileError naming the file and field; anything else (a
// yaml-cpp exception escaping, a crash, a hang) is a bug. yaml-cpp is a system library
// and not instrumented: coverage guides the fuzzer through our reader only. What is accepted passes
// validateCamera.
#include <cstddef>
#include <cstdint>
#include <string>

#include "testbed/camera_file.hpp"

using namespace cubeplan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const testbed::CameraModel camera = testbed::parseCameraFile(text, "fuzz.yml");
    testbed::validateCamera(camera);
  } catch (const testbed::CameraFileError&) {
  }
  return 0;
}
