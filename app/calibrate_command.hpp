#pragma once

#include <string>
#include <vector>

namespace cubeplan::app {

/// `cubeplan-cli calibrate --board WxH --square S [--pattern chessboard|acircles]
/// [--flags a,b] --out DIR IMAGE|FOLDER...`: detects the board in every image (a folder
/// stands for its image files, sorted by name), calibrates, writes DIR/camera.yml (OpenCV
/// FileStorage) and DIR/camera_info.yaml (ROS camera_info) atomically, and prints the
/// RMS, K and D with 95 % intervals, the worst views and the verdicts of OpenCV
/// interactive-calibration's and ROS camera_calibration's rules. `args` is the whole
/// command line after the program name ("calibrate" first). Returns the exit code: 0
/// calibrated, 2 bad command line, 3 invalid input (a missing or unreadable image, a bad
/// --board, --square or --flags, no board found in any image, too few views, a file that
/// cannot be written); the message names the option or the file.
int runCalibrate(const std::vector<std::string>& args);

/// The usage lines of the command, for cubeplan-cli --help.
extern const char* const kCalibrateUsage;

}  // namespace cubeplan::app
