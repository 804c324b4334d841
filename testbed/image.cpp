#include "testbed/image.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string_view>

#include "scene/atomic_file.hpp"

namespace cubeplan::testbed {

bool isImageFile(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"}) {
    if (ext == e) {
      return true;
    }
  }
  return false;
}

Image readImage(const std::string& path, bool colour) {
  cv::Mat m;
  try {
    m = cv::imread(path, colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw ImageError(path + ": cannot decode the image (" + e.what() + ")");
  }
  if (m.empty())
    throw ImageError(path + ": missing, unreadable or not an image");
  Image image;
  image.width = m.cols;
  image.height = m.rows;
  image.channels = m.channels();
  image.pixels.resize(static_cast<std::size_t>(m.cols) * m.rows * m.channels());
  for (int y = 0; y < m.rows; ++y) {
    const auto* row = m.ptr<std::uint8_t>(y);
    std::copy(row, row + static_cast<std::size_t>(m.cols) * m.channels(),
              image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * m.cols * m.channels());
  }
  return image;
}

void writePng(const std::string& path, const Image& image) {
  if (image.empty())
    throw ImageError(path + ": empty image");
  const cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                  const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", m, bytes))
    throw ImageError(path + ": cannot encode PNG");
  try {
    scene::writeFileAtomically(
        path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const scene::FileWriteError& e) {
    throw ImageError(e.what());
  }
}

}  // namespace cubeplan::testbed
