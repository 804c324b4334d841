#include "app/calibrate_command.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <system_error>

#include "app/plan_command.hpp"  // exit codes
#include "testbed/calibration.hpp"
#include "testbed/camera_file.hpp"
#include "testbed/image.hpp"

namespace cubeplan::app {

const char* const kCalibrateUsage =
    R"(  calibrate --board WxH --square S --out DIR [--pattern chessboard|acircles]
            [--flags F1,F2,...] IMAGE|FOLDER...
            Calibrate a camera from views of a board: WxH inner corners of a
            chessboard (e.g. 9x6) with S m squares, or OpenCV's asymmetric circles
            grid (W circles per row, H rows, S m spacing). A folder stands for its
            image files. Flags (default none, OpenCV's default): fix-aspect-ratio,
            zero-tangential, fix-k3, rational-model. Writes atomically
            DIR/camera.yml (OpenCV FileStorage) and DIR/camera_info.yaml (ROS
            camera_info); prints the RMS, K and D with 95 % intervals, the worst
            views, ROS's linearity error (undistorted corners from their rows'
            and columns' lines) and whether the views are enough by OpenCV
            interactive-calibration's and ROS camera_calibration's rules.
)";

namespace {

namespace fs = std::filesystem;
namespace tb = cubeplan::testbed;

struct InvalidInput {
  std::string message;
};

std::vector<std::string> expandInputs(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> inside;
      for (const auto& e : fs::directory_iterator(in, ec))
        if (e.is_regular_file() && tb::isImageFile(e.path().string()))
          inside.push_back(e.path().string());
      if (ec)
        throw InvalidInput{in + ": cannot list the folder (" + ec.message() + ")"};
      if (inside.empty())
        throw InvalidInput{in + ": the folder holds no image files"};
      std::sort(inside.begin(), inside.end());
      files.insert(files.end(), inside.begin(), inside.end());
    } else {
      files.push_back(in);
    }
  }
  return files;
}

double parseSquare(const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v) || !(v > 0.0))
    throw InvalidInput{"--square: '" + text + "' is not a positive number of metres"};
  return v;
}

void printEstimate(const char* name, const tb::Estimate& e) {
  if (e.halfWidth > 0.0)
    std::printf("  %-3s %14.6g ± %.3g (95 %%)\n", name, e.value, e.halfWidth);
  else
    std::printf("  %-3s %14.6g (fixed by a flag)\n", name, e.value);
}

void printVerdict(const char* tool, const tb::Verdict& v) {
  std::printf("\n%s\n", v.summary.c_str());
  for (const auto& c : v.checks)
    std::printf("  %s: %s\n", tool, c.c_str());
}

int calibrate(const std::vector<std::string>& args) {
  tb::Board board;
  bool haveBoard = false, haveSquare = false;
  std::string flagsText, outDir;
  std::vector<std::string> inputs;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "cubeplan-cli calibrate: %s needs a value\n", a.c_str());
        throw kExitUsage;
      }
      return args[++i];
    };
    if (a == "--board") {
      const std::string& v = value();
      try {
        tb::parseBoardSize(v, board);
      } catch (const tb::CalibrationError& e) {
        throw InvalidInput{std::string("--") + e.what()};
      }
      haveBoard = true;
    } else if (a == "--square") {
      board.spacing = parseSquare(value());
      haveSquare = true;
    } else if (a == "--pattern") {
      const std::string& v = value();
      if (v == "chessboard")
        board.kind = tb::BoardKind::Chessboard;
      else if (v == "acircles")
        board.kind = tb::BoardKind::AsymmetricCircles;
      else
        throw InvalidInput{"--pattern: '" + v + "' is not chessboard or acircles"};
    } else if (a == "--flags") {
      flagsText = value();
    } else if (a == "--out") {
      outDir = value();
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "cubeplan-cli calibrate: unknown option '%s'\n", a.c_str());
      return kExitUsage;
    } else {
      inputs.push_back(a);
    }
  }
  if (!haveBoard || !haveSquare || outDir.empty() || inputs.empty()) {
    std::fputs(
        "usage: cubeplan-cli calibrate --board WxH --square S --out DIR IMAGE... (see "
        "--help)\n",
        stderr);
    return kExitUsage;
  }
  tb::CalibrationFlags flags;
  try {
    flags = tb::parseFlags(flagsText);
  } catch (const tb::CalibrationError& e) {
    throw InvalidInput{std::string("--") + e.what()};
  }

  // Read every image first: a missing file stops the run before any work is written.
  const std::vector<std::string> files = expandInputs(inputs);
  std::vector<std::string> names;
  std::vector<tb::Detection> views;
  int width = 0, height = 0;
  for (const auto& f : files) {
    tb::Image image;
    std::error_code missing;
    if (!fs::exists(f, missing))
      throw InvalidInput{f + ": missing (no such file)"};
    try {
      image = tb::readImage(f);
    } catch (const tb::ImageError& e) {
      throw InvalidInput{e.what()};
    }
    tb::Detection d = tb::detectBoard(image, board);
    if (!d.found) {
      std::printf("%s: no %dx%d board found, skipped\n", f.c_str(), board.width, board.height);
      continue;
    }
    if (!views.empty() && (image.width != width || image.height != height))
      throw InvalidInput{f + ": " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + ", the other views are " +
                         std::to_string(width) + "x" + std::to_string(height) +
                         " (one camera, one image size)"};
    width = image.width;
    height = image.height;
    names.push_back(fs::path(f).filename().string());
    views.push_back(std::move(d));
  }
  if (views.empty())
    throw InvalidInput{
        "no " + std::to_string(board.width) + "x" + std::to_string(board.height) +
        (board.kind == tb::BoardKind::Chessboard ? " chessboard" : " asymmetric circles grid") +
        " found in any of the " + std::to_string(files.size()) +
        " images (check --board: inner corners, not squares)"};
  std::printf("board found in %zu of %zu images (%dx%d px)\n", views.size(), files.size(), width,
              height);
  tb::CalibrationResult r;
  try {
    r = tb::calibrate(views, board, flags);
  } catch (const tb::CalibrationError& e) {
    throw InvalidInput{e.what()};
  }

  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec)
    throw InvalidInput{outDir + ": cannot create the folder (" + ec.message() + ")"};
  const std::string yml = (fs::path(outDir) / "camera.yml").string();
  const std::string ros = (fs::path(outDir) / "camera_info.yaml").string();
  try {
    tb::writeOpenCvCameraFile(yml, r.camera, r.record());
    tb::writeRosCameraInfo(ros, r.camera);
  } catch (const tb::CameraFileError& e) {
    throw InvalidInput{e.what()};
  }

  std::printf("flags: %s\n",
              flags.names().empty() ? "none (OpenCV's default)" : flags.names().c_str());
  std::printf("RMS reprojection error: %.4f px over %zu views\n", r.rms, views.size());
  std::printf("K:\n");
  for (int i = 0; i < 3; ++i)
    std::printf("  [%12.6f %12.6f %12.6f]\n", r.camera.K(i, 0), r.camera.K(i, 1), r.camera.K(i, 2));
  printEstimate("fx", r.fx);
  printEstimate("fy", r.fy);
  printEstimate("cx", r.cx);
  printEstimate("cy", r.cy);
  std::printf("D (k1 k2 p1 p2 k3%s):\n", r.distortion.size() > 5 ? " k4 k5 k6" : "");
  const char* dNames[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  for (std::size_t i = 0; i < r.distortion.size() && i < 8; ++i)
    printEstimate(dNames[i], r.distortion[i]);
  std::vector<std::size_t> order(r.perViewRms.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return r.perViewRms[a] > r.perViewRms[b]; });
  std::printf("worst views (RMS px):");
  for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k)
    std::printf(" %s %.3f%s", names[order[k]].c_str(), r.perViewRms[order[k]],
                k + 1 < std::min<std::size_t>(3, order.size()) ? "," : "");
  std::printf("\n");
  // ROS's linearity error: the undistorted corners' distance from their lines.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return r.perViewLinearity[a] > r.perViewLinearity[b];
  });
  std::printf(
      "linearity error (ROS, undistorted corners from their rows' and columns' lines): "
      "%.4f px RMS; least straight views:",
      r.linearity);
  for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()); ++k)
    std::printf(" %s %.3f%s", names[order[k]].c_str(), r.perViewLinearity[order[k]],
                k + 1 < std::min<std::size_t>(3, order.size()) ? "," : "");
  std::printf("\n");

  std::vector<tb::ViewMetrics> metrics;
  for (const auto& v : views)
    metrics.push_back(tb::viewMetrics(v, board));
  printVerdict("interactive-calibration",
               tb::interactiveCalibrationVerdict(r, tb::coverage(views)));
  printVerdict("ROS", tb::rosVerdict(tb::rosProgress(metrics)));
  std::printf("\nwrote %s, %s\n", yml.c_str(), ros.c_str());
  return kExitOk;
}

}  // namespace

int runCalibrate(const std::vector<std::string>& args) {
  try {
    return calibrate(args);
  } catch (const InvalidInput& e) {
    std::fprintf(stderr, "cubeplan-cli calibrate: invalid input: %s\n", e.message.c_str());
    return kExitInvalidInput;
  } catch (int code) {
    return code;
  }
}

}  // namespace cubeplan::app
