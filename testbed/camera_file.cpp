#include "testbed/camera_file.hpp"

#include <yaml-cpp/yaml.h>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string_view>

#include "scene/atomic_file.hpp"

namespace cubeplan::testbed {

namespace {

bool finite(double v) {
  return std::isfinite(v);
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string list(const std::vector<double>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i)
    s += (i ? ", " : "") + number(values[i]);
  return s + "]";
}

void validateOrThrow(const std::string& path, const CameraModel& camera) {
  try {
    validateCamera(camera);
  } catch (const std::invalid_argument& e) {
    throw CameraFileError(path, e.what());
  }
}

void writeAtomically(const std::string& path, const std::string& text) {
  try {
    scene::writeFileAtomically(path, text);
  } catch (const scene::FileWriteError& e) {
    throw CameraFileError(path, std::string("cannot write: ") + e.what());
  }
}

cv::Mat toMat(const Eigen::Matrix3d& K) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m.at<double>(r, c) = K(r, c);
  return m;
}

std::string localTime() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%c", &tm);
  return buf;
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CameraFileError(path, "cannot open the file (missing or unreadable)");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad())
    throw CameraFileError(path, "cannot read the file");
  return s.str();
}

/// The top-level map's fields by name. A camera file is a map whose keys are plain
/// scalars, each given once: another root, a key that is not a scalar or a key given
/// twice is refused (yaml-cpp would silently keep one of the two).
class Fields {
 public:
  Fields(const YAML::Node& root, const std::string& path) : path_(path) {
    if (!root.IsMap())
      throw CameraFileError(path, "expected a map of fields at the top level");
    for (const auto& kv : root) {
      if (!kv.first.IsScalar())
        throw CameraFileError(path, "line " + std::to_string(kv.first.Mark().line + 1) +
                                        ": a field name must be a plain name");
      const std::string key = kv.first.Scalar();
      for (const auto& [k, v] : fields_)
        if (k == key)
          throw CameraFileError(path, key + ": given twice");
      fields_.emplace_back(key, kv.second);
    }
  }
  /// The field's node; an undefined node when absent.
  YAML::Node operator[](const std::string& key) const {
    for (const auto& [k, v] : fields_)
      if (k == key)
        return v;
    return YAML::Node(YAML::NodeType::Undefined);
  }
  YAML::Node required(const std::string& key) const {
    YAML::Node n = (*this)[key];
    if (!n.IsDefined() || n.IsNull())
      throw CameraFileError(path_, key + ": required field is missing");
    return n;
  }

 private:
  std::string path_;
  std::vector<std::pair<std::string, YAML::Node>> fields_;
};

/// A scalar as T with yaml-cpp's strict conversion (the whole scalar must be the number).
template <class T>
bool scalarAs(const YAML::Node& n, T* out) {
  if (!n.IsScalar())
    return false;
  return YAML::convert<T>::decode(n, *out);
}

int intOf(const YAML::Node& n, const std::string& path, const std::string& field) {
  int v = 0;
  if (!scalarAs(n, &v))
    throw CameraFileError(path, field + ": expected an integer");
  return v;
}

double numberOf(const YAML::Node& n, const std::string& path, const std::string& field) {
  double v = 0.0;
  if (!scalarAs(n, &v))
    throw CameraFileError(path, field + ": expected a number");
  return v;
}

int readInt(const Fields& fields, const std::string& path, const std::string& field) {
  return intOf(fields.required(field), path, field);
}

/// A matrix node: a map with integer rows and cols and a data list of rows × cols
/// numbers, row-major (OpenCV's !!opencv-matrix adds dt, ROS's has no tag). Sizes are
/// bounded (a camera file's matrices are at most 3 × 4 and 1 × 14).
std::vector<double> readMatrix(const YAML::Node& n, const std::string& path,
                               const std::string& field, bool opencv, int* rows, int* cols) {
  if (!n.IsMap())
    throw CameraFileError(path, opencv ? field + ": expected an !!opencv-matrix"
                                       : field + ": expected a map with rows, cols and data");
  for (const char* key : {"rows", "cols", "data"})
    if (!n[key].IsDefined())
      throw CameraFileError(path, field + "." + key + ": required field is missing");
  if (opencv) {
    // OpenCV writes the tag as "!!opencv-matrix"; yaml-cpp expands "!!" to the YAML
    // tag prefix.
    if (!n.Tag().ends_with("opencv-matrix"))
      throw CameraFileError(path, field + ": expected an !!opencv-matrix");
    std::string dt;
    if (!scalarAs(n["dt"], &dt) || dt.size() != 1 ||
        std::string_view("ucwsifd").find(dt[0]) == std::string_view::npos)
      throw CameraFileError(path, field + ".dt: expected one of u, c, w, s, i, f, d");
  }
  *rows = intOf(n["rows"], path, field + ".rows");
  *cols = intOf(n["cols"], path, field + ".cols");
  const YAML::Node data = n["data"];
  if (!data.IsSequence())
    throw CameraFileError(path, field + ".data: expected a list of numbers");
  if (*rows < 0 || *cols < 0 || *rows > 16 || *cols > 16 ||
      static_cast<std::size_t>(*rows) * static_cast<std::size_t>(*cols) != data.size())
    throw CameraFileError(path, field + ".data: has " + std::to_string(data.size()) +
                                    " numbers, rows × cols = " + std::to_string(*rows) + " × " +
                                    std::to_string(*cols));
  std::vector<double> v;
  v.reserve(data.size());
  for (std::size_t i = 0; i < data.size(); ++i)
    v.push_back(numberOf(data[i], path, field + ".data[" + std::to_string(i) + "]"));
  return v;
}

Eigen::Matrix3d toK(const std::vector<double>& v, int rows, int cols, const std::string& path) {
  if (rows != 3 || cols != 3)
    throw CameraFileError(path, "camera_matrix: expected 3 × 3, found " + std::to_string(rows) +
                                    " × " + std::to_string(cols));
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      K(r, c) = v[static_cast<std::size_t>(r * 3 + c)];
  return K;
}

}  // namespace

void validateCamera(const CameraModel& camera) {
  if (camera.width <= 0)
    throw std::invalid_argument("image_width: must be a positive number of pixels");
  if (camera.height <= 0)
    throw std::invalid_argument("image_height: must be a positive number of pixels");
  const Eigen::Matrix3d& K = camera.K;
  if (!K.allFinite())
    throw std::invalid_argument("camera_matrix: every element must be a finite number");
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0))
    throw std::invalid_argument("camera_matrix: fx and fy must be positive");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
    throw std::invalid_argument(
        "camera_matrix: expected [fx s cx; 0 fy cy; 0 0 1] (a pinhole camera matrix)");
  const std::size_t n = camera.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
    throw std::invalid_argument("distortion_coefficients: " + std::to_string(n) +
                                " coefficients; OpenCV's model takes 0, 4, 5, 8, 12 or 14");
  for (std::size_t i = 0; i < n; ++i)
    if (!finite(camera.distortion[i]))
      throw std::invalid_argument("distortion_coefficients: coefficient " + std::to_string(i) +
                                  " is not a finite number");
}

void writeOpenCvCameraFile(const std::string& path, const CameraModel& camera,
                           const CalibrationRecord& record) {
  validateOrThrow(path, camera);
  if (!record.perViewRms.empty() && !record.extrinsics.empty() &&
      record.perViewRms.size() != record.extrinsics.size())
    throw CameraFileError(path,
                          "per_view_reprojection_errors and extrinsic_parameters: "
                          "different numbers of views");
  std::string text;
  try {
    cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fs << "calibration_time"
       << (record.calibrationTime.empty() ? localTime() : record.calibrationTime);
    fs << "nframes"
       << static_cast<int>(std::max(record.perViewRms.size(), record.extrinsics.size()));
    fs << "image_width" << camera.width;
    fs << "image_height" << camera.height;
    fs << "board_width" << record.boardWidth;
    fs << "board_height" << record.boardHeight;
    fs << "square_size" << record.squareSize;
    if (record.flags & cv::CALIB_FIX_ASPECT_RATIO)
      fs << "aspectRatio" << record.aspectRatio;
    if (record.flags != 0) {
      // The sample's comment spelling the flags out.
      std::string names;
      const std::pair<int, const char*> known[] = {
          {cv::CALIB_USE_INTRINSIC_GUESS, "+use_intrinsic_guess"},
          {cv::CALIB_FIX_ASPECT_RATIO, "+fix_aspectRatio"},
          {cv::CALIB_FIX_PRINCIPAL_POINT, "+fix_principal_point"},
          {cv::CALIB_ZERO_TANGENT_DIST, "+zero_tangent_dist"},
          {cv::CALIB_FIX_K3, "+fix_k3"},
          {cv::CALIB_RATIONAL_MODEL, "+rational_model"}};
      for (const auto& [bit, name] : known)
        if (record.flags & bit)
          names += name;
      if (!names.empty())
        fs.writeComment("flags: " + names);
    }
    fs << "flags" << record.flags;
    fs << "camera_matrix" << toMat(camera.K);
    cv::Mat D(static_cast<int>(camera.distortion.size()), 1, CV_64F);
    for (std::size_t i = 0; i < camera.distortion.size(); ++i)
      D.at<double>(static_cast<int>(i)) = camera.distortion[i];
    if (camera.distortion.empty())
      D = cv::Mat::zeros(5, 1, CV_64F);
    fs << "distortion_coefficients" << D;
    fs << "avg_reprojection_error" << record.rms;
    if (!record.perViewRms.empty())
      fs << "per_view_reprojection_errors" << cv::Mat(record.perViewRms, true);
    if (!record.extrinsics.empty()) {
      cv::Mat e(static_cast<int>(record.extrinsics.size()), 6, CV_64F);
      for (int r = 0; r < e.rows; ++r)
        for (int c = 0; c < 6; ++c)
          e.at<double>(r, c) =
              record.extrinsics[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      fs.writeComment("a set of 6-tuples (rotation vector + translation vector) for each view");
      fs << "extrinsic_parameters" << e;
    }
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw CameraFileError(path, std::string("cannot encode the camera: ") + e.err);
  }
  writeAtomically(path, text);
}

void writeRosCameraInfo(const std::string& path, const CameraModel& camera) {
  validateOrThrow(path, camera);
  std::vector<double> D = camera.distortion;
  std::string model;
  if (D.size() <= 5) {
    D.resize(5, 0.0);
    model = "plumb_bob";
  } else if (D.size() <= 8) {
    D.resize(8, 0.0);
    model = "rational_polynomial";
  } else {
    throw CameraFileError(path, "distortion_coefficients: " + std::to_string(D.size()) +
                                    " coefficients cannot be written as ROS camera_info "
                                    "(plumb_bob takes 5, rational_polynomial 8)");
  }
  for (char ch : camera.name)
    if (ch == '\n' || ch == '\r' || ch == '"' || ch == '\\')
      throw CameraFileError(path,
                            "camera_name: must not contain quotes, backslashes or "
                            "line breaks");
  Eigen::Matrix3d Kp = camera.K;
  try {
    const cv::Mat ncm = cv::getOptimalNewCameraMatrix(toMat(camera.K), cv::Mat(D, true),
                                                      cv::Size(camera.width, camera.height), 0.0);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        Kp(r, c) = ncm.at<double>(r, c);
  } catch (const cv::Exception& e) {
    throw CameraFileError(path, std::string("projection_matrix: ") + e.err);
  }
  std::vector<double> Kv, Pv;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      Kv.push_back(camera.K(r, c));
      Pv.push_back(Kp(r, c));
    }
    Pv.push_back(0.0);
  }
  std::string t;
  t += "image_width: " + std::to_string(camera.width) + "\n";
  t += "image_height: " + std::to_string(camera.height) + "\n";
  t += "camera_name: \"" + camera.name + "\"\n";
  t += "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " + list(Kv) + "\n";
  t += "distortion_model: " + model + "\n";
  t += "distortion_coefficients:\n  rows: 1\n  cols: " + std::to_string(D.size()) +
       "\n  data: " + list(D) + "\n";
  t += "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  t += "projection_matrix:\n  rows: 3\n  cols: 4\n  data: " + list(Pv) + "\n";
  writeAtomically(path, t);
}

CameraModel readCameraFile(const std::string& path, CameraFileFormat* format) {
  return parseCameraFile(readText(path), path, format);
}

namespace {

CameraModel parseCameraText(std::string text, const std::string& path, CameraFileFormat* format);

}  // namespace

CameraModel parseCameraFile(std::string text, const std::string& path, CameraFileFormat* format) {
  // yaml-cpp reports syntax errors as YAML::ParserException (handled where the text is
  // parsed) and a document nested beyond its recursion guard as YAML::DeepRecursion;
  // every other exception on the way becomes a CameraFileError too.
  try {
    return parseCameraText(std::move(text), path, format);
  } catch (const CameraFileError&) {
    throw;
  } catch (const std::exception& e) {
    throw CameraFileError(path, std::string("not a valid YAML camera file (") + e.what() + ")");
  }
}

namespace {

/// The text is read with yaml-cpp (the YAML library ROS's camera_calibration_parsers
/// reads camera_info with; fuzzed upstream, with a recursion guard). OpenCV's own
/// FileStorage parser, used until the fuzzer found three inputs that made OpenCV 4.6
/// loop forever (tests/data/fuzz/camera-second-document.yml,
/// camera-directive-after-start.yml, camera-top-level-sequence.yml), reads none of it.
/// Before parsing, what cannot be a camera file is refused by its shape, naming the line:
/// - more than kMaxCameraFileBytes (a camera file of either format is about 1 KiB, a
///   calibration's with 50 views' extrinsics about 10 KiB);
/// - a NUL or another control character than tab, line feed and carriage return (not a
///   YAML text);
/// - flow collections ([...], {...}) nested deeper than kMaxCameraFileNesting (a camera
///   file nests one: `data: [...]`);
/// - anything but blank lines and comments after a document end marker ("..." at the
///   start of a line), or a second "---" document: a camera file is one YAML document;
/// - a directive line ('%') other than OpenCV's `%YAML:1.0` on the first line (OpenCV
///   writes that one only, ROS files have none);
/// - a line that starts with '-' (a top-level sequence item) other than the "---" marker:
///   both formats are maps at the top level.
constexpr std::size_t kMaxCameraFileBytes = 64 * 1024;
constexpr int kMaxCameraFileNesting = 8;

void checkCameraText(const std::string& text, const std::string& path) {
  if (text.size() > kMaxCameraFileBytes)
    throw CameraFileError(path, "the file is " + std::to_string(text.size()) +
                                    " bytes; camera files above " +
                                    std::to_string(kMaxCameraFileBytes) + " bytes are refused");
  int depth = 0;
  char quote = 0;
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      ++line;
      quote = 0;  // a quote left open at the line's end counts as closed
      continue;
    }
    if (c < 0x20 && c != '\t' && c != '\r')
      throw CameraFileError(path, "line " + std::to_string(line) + ": control character " +
                                      std::to_string(c) + ": not a YAML text file");
    if (quote != 0) {
      if (c == static_cast<unsigned char>(quote))
        quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = static_cast<char>(c);
    } else if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n')
        ++i;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxCameraFileNesting)
        throw CameraFileError(path, "line " + std::to_string(line) + ": collections nested " +
                                        "deeper than " + std::to_string(kMaxCameraFileNesting) +
                                        " levels");
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  // One document: "---" starts at most one, and after "..." only blanks and comments.
  bool content = false, ended = false;
  int starts = 0;
  std::istringstream lines(text);
  std::string l;
  for (line = 1; std::getline(lines, l); ++line) {
    const std::size_t first = l.find_first_not_of(" \t\r");
    if (first == std::string::npos || l[first] == '#')
      continue;
    if (l[first] == '%' && !(line == 1 && l.rfind("%YAML", 0) == 0))
      throw CameraFileError(path, "line " + std::to_string(line) +
                                      ": a YAML directive other than %YAML on the first line");
    const bool isStart = l.rfind("---", 0) == 0;
    const bool isEnd = l.rfind("...", 0) == 0;
    if (ended || (isStart && (content || starts > 0)))
      throw CameraFileError(path, "line " + std::to_string(line) +
                                      ": a second YAML document (a camera file holds one)");
    if (l[0] == '-' && !isStart)
      throw CameraFileError(path, "line " + std::to_string(line) +
                                      ": a top-level sequence item (a camera file is a map)");
    if (isStart)
      ++starts;
    else if (isEnd)
      ended = true;
    else if (l[first] != '%')
      content = true;
  }
}

CameraModel parseCameraText(std::string text, const std::string& path, CameraFileFormat* format) {
  checkCameraText(text, path);
  // OpenCV writes "%YAML:1.0" as its first line, which is not YAML's "%YAML 1.x"
  // directive: the line is blanked (line numbers in messages stay the file's).
  if (text.rfind("%YAML", 0) == 0)
    text.erase(0, std::min(text.find('\n'), text.size()));
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw CameraFileError(path, "not a valid YAML camera file (line " +
                                    std::to_string(e.mark.line + 1) + ", column " +
                                    std::to_string(e.mark.column + 1) + ": " + e.msg + ")");
  }
  const Fields fields(root, path);

  CameraModel camera;
  camera.width = readInt(fields, path, "image_width");
  camera.height = readInt(fields, path, "image_height");
  const YAML::Node km = fields.required("camera_matrix");
  const bool opencv = km.IsMap() && km["dt"].IsDefined();
  if (format)
    *format = opencv ? CameraFileFormat::OpenCv : CameraFileFormat::Ros;
  int rows = 0, cols = 0;
  const std::vector<double> k = readMatrix(km, path, "camera_matrix", opencv, &rows, &cols);
  camera.K = toK(k, rows, cols, path);
  if (const YAML::Node name = fields["camera_name"]; name.IsDefined()) {
    if (!scalarAs(name, &camera.name))
      throw CameraFileError(path, "camera_name: expected a name");
  }
  if (opencv) {
    camera.distortion = readMatrix(fields.required("distortion_coefficients"), path,
                                   "distortion_coefficients", true, &rows, &cols);
    if (rows != 1 && cols != 1)
      throw CameraFileError(path, "distortion_coefficients: expected a row or column vector");
  } else {
    std::string model = "plumb_bob";
    if (const YAML::Node m = fields["distortion_model"]; m.IsDefined()) {
      if (!scalarAs(m, &model))
        throw CameraFileError(path, "distortion_model: expected a name");
    }
    if (model != "plumb_bob" && model != "rational_polynomial")
      throw CameraFileError(path, "distortion_model: '" + model +
                                      "' is not supported (plumb_bob or rational_polynomial; "
                                      "a fisheye camera needs another model)");
    camera.distortion = readMatrix(fields.required("distortion_coefficients"), path,
                                   "distortion_coefficients", false, &rows, &cols);
    if (rows != 1 && cols != 1)
      throw CameraFileError(path, "distortion_coefficients: expected a row or column vector");
    const std::size_t n = camera.distortion.size();
    if (model == "plumb_bob" && n != 4 && n != 5 && n != 0)
      throw CameraFileError(path,
                            "distortion_coefficients: plumb_bob takes 5 coefficients, "
                            "found " +
                                std::to_string(n));
    if (model == "rational_polynomial" && n != 8)
      throw CameraFileError(path,
                            "distortion_coefficients: rational_polynomial takes 8 "
                            "coefficients, found " +
                                std::to_string(n));
  }
  validateOrThrow(path, camera);
  return camera;
}

}  // namespace

}  // namespace cubeplan::testbed
