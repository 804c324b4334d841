#include "testbed/pose_source.hpp"

namespace cubeplan::testbed {

const char* toString(PoseStatus status) {
  switch (status) {
    case PoseStatus::Found:
      return "found";
    case PoseStatus::NoVehicle:
      return "no vehicle";
    case PoseStatus::TooFewLeds:
      return "too few LEDs";
    case PoseStatus::PoorFit:
      return "poor fit";
    case PoseStatus::SaturatedImage:
      return "saturated image";
    case PoseStatus::BlackImage:
      return "black image";
    case PoseStatus::WrongSize:
      return "wrong image size";
  }
  return "unknown";
}

}  // namespace cubeplan::testbed
