#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "testbed/image.hpp"

/// A live camera or a video as a stream of testbed::Image frames (cv::VideoCapture inside,
/// no OpenCV type outside): a device index ("0", "1", ...: all digits) or anything
/// cv::VideoCapture opens by name (a video file, a stream URL, an image-sequence pattern
/// such as "frames/%03d.png").
///
/// Thread safety: one thread at a time (read() blocks until the camera delivers a frame);
/// the object may move between threads between calls.
namespace cubeplan::testbed {

/// The source could not be opened or read; what() names it.
struct VideoSourceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class VideoSource {
 public:
  /// Opens `source`; throws VideoSourceError naming it when it cannot be opened.
  explicit VideoSource(const std::string& source);
  ~VideoSource();
  VideoSource(const VideoSource&) = delete;
  VideoSource& operator=(const VideoSource&) = delete;

  /// The next frame (8-bit: grey stays grey, anything else becomes B, G, R), or
  /// std::nullopt at the end of the stream. Throws VideoSourceError when the camera fails.
  std::optional<Image> read();
  const std::string& source() const { return source_; }
  long framesRead() const { return framesRead_; }

 private:
  struct Capture;
  std::unique_ptr<Capture> capture_;
  std::string source_;
  long framesRead_ = 0;
};

}  // namespace cubeplan::testbed
