#include "testbed/video_source.hpp"

#include <algorithm>
#include <cctype>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace cubeplan::testbed {

struct VideoSource::Capture {
  cv::VideoCapture capture;
};

namespace {

Image toImage(const cv::Mat& frame) {
  cv::Mat m = frame;
  if (m.depth() != CV_8U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(m.reshape(1), &lo, &hi);
    m.convertTo(m, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0);
  }
  if (m.channels() == 4)
    cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  else if (m.channels() == 2)
    cv::cvtColor(m, m, cv::COLOR_BGR5652BGR);
  Image image;
  image.width = m.cols;
  image.height = m.rows;
  image.channels = m.channels();
  const std::size_t row = static_cast<std::size_t>(m.cols) * m.channels();
  image.pixels.resize(row * static_cast<std::size_t>(m.rows));
  for (int y = 0; y < m.rows; ++y)
    std::copy(
        m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + row,
        image.pixels.begin() + static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(y)));
  return image;
}

}  // namespace

VideoSource::VideoSource(const std::string& source)
    : capture_(std::make_unique<Capture>()), source_(source) {
  const bool index = !source.empty() && source.size() < 4 &&
                     std::all_of(source.begin(), source.end(),
                                 [](unsigned char c) { return std::isdigit(c) != 0; });
  try {
    if (index)
      capture_->capture.open(std::stoi(source));
    else
      capture_->capture.open(source);
  } catch (const cv::Exception& e) {
    throw VideoSourceError("camera '" + source + "': " + e.err);
  }
  if (!capture_->capture.isOpened())
    throw VideoSourceError("camera '" + source +
                           "': cannot open it (no such device, file or stream)");
}

VideoSource::~VideoSource() = default;

std::optional<Image> VideoSource::read() {
  cv::Mat frame;
  try {
    if (!capture_->capture.read(frame) || frame.empty())
      return std::nullopt;
  } catch (const cv::Exception& e) {
    throw VideoSourceError("camera '" + source_ + "': " + e.err);
  }
  ++framesRead_;
  return toImage(frame);
}

}  // namespace cubeplan::testbed
