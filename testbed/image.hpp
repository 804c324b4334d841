#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

/// The testbed room's own image type, so that no header of testbed/ exposes OpenCV: the
/// widgets and the command line see 8-bit images as plain bytes.
namespace cubeplan::testbed {

/// An 8-bit image, rows top to bottom, `channels` bytes per pixel (1: grey, 3: B, G, R as
/// OpenCV stores them), no padding between rows.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<std::uint8_t> pixels;  ///< width · height · channels bytes

  bool empty() const { return width <= 0 || height <= 0 || pixels.empty(); }
  std::uint8_t at(int x, int y, int c = 0) const {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
};

/// Thrown by readImage for a missing, unreadable or undecodable file; what() names it.
struct ImageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// True for the file names whose extension (any case) is one of the image formats the
/// folder sources read: .png .jpg .jpeg .bmp .tif .tiff .pgm .ppm.
bool isImageFile(const std::string& path);

/// Reads an image file (PNG, JPEG, ...: what OpenCV's imgcodecs decodes) as grey (1
/// channel) or colour (3 channels, B G R).
Image readImage(const std::string& path, bool colour = false);

/// Writes `image` as PNG, atomically (a temporary file renamed over `path`); throws
/// ImageError naming the file when it cannot.
void writePng(const std::string& path, const Image& image);

}  // namespace cubeplan::testbed
