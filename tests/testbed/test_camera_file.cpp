#include "testbed/camera_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace tb = cubeplan::testbed;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(CUBEPLAN_TEST_DATA) + "/calib";

fs::path tempDir() {
  const fs::path d =
      fs::temp_directory_path() /
      ("cubeplan-camera-file-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// Relative difference, with an absolute floor of 1 for values near zero.
double rel(double a, double b) {
  return std::abs(a - b) / std::max(1.0, std::abs(b));
}

// What parseCameraFile says of `text` named "c.yml": its error, or "accepted".
std::string messageOf(const std::string& text) {
  try {
    (void)tb::parseCameraFile(text, "c.yml");
  } catch (const tb::CameraFileError& e) {
    return e.what();
  }
  return "accepted";
}

tb::CameraModel randomCamera(std::mt19937& rng, std::size_t nd) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  tb::CameraModel c;
  c.width = 640 + static_cast<int>(rng() % 1000);
  c.height = 480 + static_cast<int>(rng() % 700);
  c.K << 500.0 + 400.0 * std::abs(u(rng)), 1e-3 * u(rng), c.width / 2.0 + 20 * u(rng), 0.0,
      500.0 + 400.0 * std::abs(u(rng)), c.height / 2.0 + 20 * u(rng), 0.0, 0.0, 1.0;
  for (std::size_t i = 0; i < nd; ++i)
    c.distortion.push_back(u(rng) * std::pow(10.0, -static_cast<double>(rng() % 6)));
  c.name = "cam_" + std::to_string(nd);
  return c;
}

void expectSame(const tb::CameraModel& a, const tb::CameraModel& b, std::size_t padTo) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      EXPECT_LE(rel(b.K(r, c), a.K(r, c)), 1e-12) << "K(" << r << "," << c << ")";
  ASSERT_EQ(b.distortion.size(), std::max(padTo, a.distortion.size()));
  for (std::size_t i = 0; i < b.distortion.size(); ++i) {
    const double want = i < a.distortion.size() ? a.distortion[i] : 0.0;
    EXPECT_LE(std::abs(b.distortion[i] - want), 1e-12 * std::abs(want)) << "D[" << i << "]";
  }
}

}  // namespace

// K and D survive a write and read in both formats, for every distortion length
// OpenCV's calibration produces (4, 5, 8) and for random magnitudes.
TEST(CameraFile, RoundTripBothFormats) {
  const fs::path dir = tempDir();
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    for (std::size_t nd : {4u, 5u, 8u}) {
      const tb::CameraModel cam = randomCamera(rng, nd);
      const std::string ocv = (dir / "camera.yml").string();
      const std::string ros = (dir / "camera_info.yaml").string();
      tb::writeOpenCvCameraFile(ocv, cam);
      tb::writeRosCameraInfo(ros, cam);
      tb::CameraFileFormat f1{}, f2{};
      const tb::CameraModel a = tb::readCameraFile(ocv, &f1);
      const tb::CameraModel b = tb::readCameraFile(ros, &f2);
      EXPECT_EQ(f1, tb::CameraFileFormat::OpenCv);
      EXPECT_EQ(f2, tb::CameraFileFormat::Ros);
      expectSame(cam, a, 0);
      expectSame(cam, b, nd <= 5 ? 5 : 8);
      EXPECT_EQ(b.name, cam.name);
    }
  }
  fs::remove_all(dir);
}

// The OpenCV file has the calibration sample's fields, in its order.
TEST(CameraFile, OpenCvFileHasTheSampleFields) {
  const fs::path dir = tempDir();
  std::mt19937 rng(1);
  const tb::CameraModel cam = randomCamera(rng, 5);
  tb::CalibrationRecord rec;
  rec.boardWidth = 9;
  rec.boardHeight = 6;
  rec.squareSize = 0.025;
  rec.flags = 2;  // CALIB_FIX_ASPECT_RATIO
  rec.aspectRatio = 1.0;
  rec.rms = 0.39;
  rec.perViewRms = {0.1, 0.2};
  rec.extrinsics = {{0, 0, 0, 0, 0, 1}, {0.1, 0.2, 0.3, 0.1, 0.2, 0.5}};
  const std::string p = (dir / "camera.yml").string();
  tb::writeOpenCvCameraFile(p, cam, rec);
  std::ifstream in(p);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text.rfind("%YAML:1.0", 0), 0u);
  std::size_t at = 0;
  for (const char* field :
       {"calibration_time:", "nframes: 2", "image_width:", "image_height:", "board_width: 9",
        "board_height: 6", "square_size:", "aspectRatio: 1.", "flags: 2",
        "camera_matrix: !!opencv-matrix", "distortion_coefficients: !!opencv-matrix",
        "avg_reprojection_error:", "per_view_reprojection_errors: !!opencv-matrix",
        "extrinsic_parameters: !!opencv-matrix"}) {
    const std::size_t next = text.find(field, at);
    ASSERT_NE(next, std::string::npos) << field << " missing or out of order in\n" << text;
    at = next;
  }
  fs::remove_all(dir);
}

// The ROS file has ROS's fields in ROS's order, and P = [K' | 0].
TEST(CameraFile, RosFileFieldOrder) {
  const fs::path dir = tempDir();
  std::mt19937 rng(2);
  const tb::CameraModel cam = randomCamera(rng, 5);
  const std::string p = (dir / "camera_info.yaml").string();
  tb::writeRosCameraInfo(p, cam);
  std::ifstream in(p);
  std::vector<std::string> top;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != ' ')
      top.push_back(line.substr(0, line.find(':')));
  const std::vector<std::string> want = {"image_width",          "image_height",
                                         "camera_name",          "camera_matrix",
                                         "distortion_model",     "distortion_coefficients",
                                         "rectification_matrix", "projection_matrix"};
  EXPECT_EQ(top, want);
  fs::remove_all(dir);
}

// OpenCV's own file for the shared chessboard set reads back as written.
TEST(CameraFile, ReadsOpenCvReferenceFile) {
  tb::CameraFileFormat f{};
  const tb::CameraModel c = tb::readCameraFile(kData + "/left_intrinsics.yml", &f);
  EXPECT_EQ(f, tb::CameraFileFormat::OpenCv);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_DOUBLE_EQ(c.K(0, 0), 5.3591573396163199e+02);
  EXPECT_DOUBLE_EQ(c.K(1, 2), 2.3557082909788173e+02);
  ASSERT_EQ(c.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c.distortion[4], 2.3839153080878486e-01);
}

// A ROS file as ROS writes it (no %YAML directive, unquoted name, integer zeros).
TEST(CameraFile, ReadsRosFileWithoutDirective) {
  const fs::path dir = tempDir();
  const fs::path p = dir / "ost.yaml";
  write(p,
        "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n"
        "  rows: 3\n  cols: 3\n  data: [535.9, 0, 342.3, 0, 535.8, 235.6, 0, 0, 1]\n"
        "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
        "  data: [-0.27, -0.04, 0.0018, -0.0003, 0.24]\nrectification_matrix:\n  rows: 3\n"
        "  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n"
        "  cols: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n");
  const tb::CameraModel c = tb::readCameraFile(p.string());
  EXPECT_EQ(c.name, "narrow_stereo");
  EXPECT_DOUBLE_EQ(c.K(1, 1), 535.8);
  EXPECT_DOUBLE_EQ(c.distortion[1], -0.04);
  fs::remove_all(dir);
}

// Bad files are refused with a message naming the file and the field.
TEST(CameraFile, ErrorsNameFileAndField) {
  const fs::path dir = tempDir();
  auto expectError = [&](const std::string& name, const std::string& text,
                         const std::string& needle) {
    const fs::path p = dir / name;
    write(p, text);
    try {
      tb::readCameraFile(p.string());
      ADD_FAILURE() << name << ": accepted";
    } catch (const tb::CameraFileError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(p.string() + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  const std::string K =
      "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n";
  const std::string D = "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n";
  expectError("no-width.yaml", "image_height: 480\n" + K + D, "image_width: required field");
  expectError("no-k.yaml", "image_width: 640\nimage_height: 480\n" + D, "camera_matrix: required");
  expectError("bad-fx.yaml",
              "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
              "  data: [-5, 0, 320, 0, 500, 240, 0, 0, 1]\n" +
                  D,
              "camera_matrix: fx and fy must be positive");
  expectError("short-k.yaml",
              "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
              "  data: [500, 0, 320, 0, 500, 240, 0, 0]\n" +
                  D,
              "camera_matrix.data: has 8 numbers");
  expectError("text-k.yaml",
              "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
              "  data: [500, 0, 320, 0, x, 240, 0, 0, 1]\n" +
                  D,
              "camera_matrix.data[4]: expected a number");
  expectError("fisheye.yaml",
              "image_width: 640\nimage_height: 480\n" + K +
                  "distortion_model: equidistant\ndistortion_coefficients:\n  rows: 1\n"
                  "  cols: 4\n  data: [0, 0, 0, 0]\n",
              "distortion_model: 'equidistant' is not supported");
  expectError("d3.yaml",
              "image_width: 640\nimage_height: 480\n" + K +
                  "distortion_coefficients:\n  rows: 1\n  cols: 3\n  data: [0, 0, 0]\n",
              "distortion_coefficients: plumb_bob takes 5");
  expectError("zero-height.yaml", "image_width: 640\nimage_height: 0\n" + K + D,
              "image_height: must be a positive");
  expectError("malformed.yaml", "image_width: 640\ncamera_matrix: [1, 2\n", "not a valid YAML");
  try {
    tb::readCameraFile((dir / "absent.yml").string());
    ADD_FAILURE() << "a missing file was accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yml: cannot open"), std::string::npos);
  }
  fs::remove_all(dir);
}

// Writing refuses an invalid camera and leaves an existing file alone.
TEST(CameraFile, WriteRefusesInvalidCameraAndKeepsOldFile) {
  const fs::path dir = tempDir();
  const std::string p = (dir / "camera.yml").string();
  std::mt19937 rng(3);
  const tb::CameraModel good = randomCamera(rng, 5);
  tb::writeOpenCvCameraFile(p, good);
  tb::CameraModel bad = good;
  bad.K(0, 0) = std::nan("");
  EXPECT_THROW(tb::writeOpenCvCameraFile(p, bad), tb::CameraFileError);
  bad = good;
  bad.distortion.resize(14, 0.0);
  EXPECT_THROW(tb::writeRosCameraInfo((dir / "ros.yaml").string(), bad), tb::CameraFileError);
  EXPECT_FALSE(fs::exists(dir / "ros.yaml"));
  expectSame(good, tb::readCameraFile(p), 0);
  EXPECT_THROW(tb::writeOpenCvCameraFile((dir / "no-such-dir" / "c.yml").string(), good),
               tb::CameraFileError);
  fs::remove_all(dir);
}

// Found by fuzz_calibration_yaml: "cols:(0" made OpenCV's reader allocate rows × cols
// from a garbage size (85 GB) before reading the data. yaml-cpp refuses the line; sizes
// are checked before any data is read.
TEST(CameraFile, FuzzRegressionCorruptMatrixSizeIsRefused) {
  const std::string path = std::string(CUBEPLAN_TEST_DATA) + "/fuzz/camera-bad-cols.yml";
  try {
    (void)tb::readCameraFile(path);
    FAIL() << "accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": not a valid YAML camera file (line 20, ", 0),
              0u)
        << e.what();
  }
  const std::string big =
      "image_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n  rows: 3\n"
      "  cols: 3\n  dt: d\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
      "distortion_coefficients: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n  dt: d\n"
      "  data: [0, 0, 0, 0, 0]\n";
  try {
    (void)tb::parseCameraFile(big, "big.yml");
    FAIL() << "accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              "big.yml: distortion_coefficients.data: has 5 numbers, rows × cols = 100000 × "
              "100000");
  }
}

// The reader is strict about the layout: one map at the top, each field once, OpenCV's
// matrices tagged !!opencv-matrix with a known dt, integers where integers belong.
TEST(CameraFile, StrictLayout) {
  const std::string K =
      "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
      "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1.]\n";
  const std::string D =
      "distortion_coefficients: !!opencv-matrix\n  rows: 5\n  cols: 1\n"
      "  dt: d\n  data: [0., 0., 0., 0., 0.]\n";
  const std::string size = "image_width: 640\nimage_height: 480\n";
  EXPECT_EQ(messageOf("%YAML:1.0\n---\n" + size + K + D), "accepted");
  EXPECT_EQ(messageOf(size + "image_width: 641\n" + K + D), "c.yml: image_width: given twice");
  EXPECT_EQ(messageOf("[1, 2]\n"), "c.yml: expected a map of fields at the top level");
  EXPECT_EQ(messageOf("image_width: 640.5\nimage_height: 480\n" + K + D),
            "c.yml: image_width: expected an integer");
  std::string untagged = K;
  untagged.replace(untagged.find(" !!opencv-matrix"), 16, "");
  EXPECT_EQ(messageOf(size + untagged + D), "c.yml: camera_matrix: expected an !!opencv-matrix");
  std::string badDt = D;
  badDt.replace(badDt.find("dt: d"), 5, "dt: q");
  EXPECT_EQ(messageOf(size + K + badDt),
            "c.yml: distortion_coefficients.dt: expected one of u, c, w, s, i, f, d");
  EXPECT_EQ(messageOf(size + "camera_name: [a]\n" + K + D), "c.yml: camera_name: expected a name");
}

// Found by fuzz_calibration_yaml: a document OpenCV parsed into something other than a
// map made FileStorage::operator[] throw cv::Exception out of readCameraFile, and one
// whose garbled bytes made OpenCV throw std::length_error. Both are CameraFileErrors.
TEST(CameraFile, FuzzRegressionBrokenDocumentIsACameraFileError) {
  for (const char* name : {"camera-broken-document.yml", "camera-garbled-string.yml"}) {
    const std::string path = std::string(CUBEPLAN_TEST_DATA) + "/fuzz/" + name;
    try {
      (void)tb::readCameraFile(path);
      ADD_FAILURE() << "accepted " << name;
    } catch (const tb::CameraFileError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
    }
  }
}

// Found by fuzz_calibration_yaml (-timeout=5): a valid camera file followed by a document
// end marker and a line starting with '-' made OpenCV 4.6's FileStorage::open loop
// forever (its parser expected "---" there and did not move on). A camera file is one
// YAML document: what follows "..." is refused before the text is parsed.
TEST(CameraFile, FuzzRegressionSecondDocumentIsRefused) {
  const std::string path = std::string(CUBEPLAN_TEST_DATA) + "/fuzz/camera-second-document.yml";
  try {
    (void)tb::readCameraFile(path);
    FAIL() << "accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": line 25: a second YAML document (a camera file holds one)");
  }
  // The same file with only the end marker, or a comment after it, is one document.
  std::ifstream in(std::string(CUBEPLAN_TEST_DATA) + "/vpe/camera.yml");
  const std::string camera((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(tb::parseCameraFile(camera + "...\n# end\n\n", "ok.yml").width, 640);
  EXPECT_THROW((void)tb::parseCameraFile(camera + "---\nimage_width: 2\n", "two.yml"),
               tb::CameraFileError);
}

// Found by fuzz_calibration_yaml: a '%' directive line after "--- %YAML:1.0" kept OpenCV
// 4.6's FileStorage::open busy for ever. Directives other than a first-line %YAML are
// refused before the text is parsed; the first-line directive OpenCV writes stays.
TEST(CameraFile, FuzzRegressionDirectiveAfterStartIsRefused) {
  const std::string path =
      std::string(CUBEPLAN_TEST_DATA) + "/fuzz/camera-directive-after-start.yml";
  try {
    (void)tb::readCameraFile(path);
    FAIL() << "accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": line 3: a YAML directive other than %YAML on the first line");
  }
  EXPECT_THROW((void)tb::parseCameraFile("%YAML:1.0\n--- %YAML:1.0\n%---\nx: 1\n", "d.yml"),
               tb::CameraFileError);
  EXPECT_THROW((void)tb::parseCameraFile("%TAG ! tag:x\nimage_width: 2\n", "t.yml"),
               tb::CameraFileError);
  std::ifstream in(std::string(CUBEPLAN_TEST_DATA) + "/vpe/camera.yml");
  const std::string camera((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(camera.rfind("%YAML", 0), 0U);
  EXPECT_EQ(tb::parseCameraFile(camera, "ok.yml").width, 640);
}

// Found by fuzz_calibration_yaml: a line starting with '-' after a top-level scalar (no
// "%YAML" header, so the ROS form) kept OpenCV 4.6's FileStorage::open busy for ever.
// Both formats are maps at the top level: such a line is refused before parsing.
TEST(CameraFile, FuzzRegressionTopLevelSequenceIsRefused) {
  const std::string path = std::string(CUBEPLAN_TEST_DATA) + "/fuzz/camera-top-level-sequence.yml";
  try {
    (void)tb::readCameraFile(path);
    FAIL() << "accepted";
  } catch (const tb::CameraFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": line 3: a top-level sequence item (a camera file is a map)");
  }
  EXPECT_THROW((void)tb::parseCameraFile("image_width: 2\n- 1\n", "s.yml"), tb::CameraFileError);
}

// What cannot be a camera file is refused by its shape before it is parsed, naming
// the line: a control character, collections nested deeper than 8, more than 64 KiB.
TEST(CameraFile, TextThatCannotBeACameraFileIsRefusedBeforeParsing) {
  EXPECT_EQ(messageOf(std::string("image_width: 640\nimage_height: 4") + '\0' + "80\n"),
            "c.yml: line 2: control character 0: not a YAML text file");
  EXPECT_EQ(messageOf("a: " + std::string(9, '[') + std::string(9, ']') + "\n"),
            "c.yml: line 1: collections nested deeper than 8 levels");
  // Brackets inside quoted strings and comments do not count.
  EXPECT_EQ(messageOf("camera_name: \"" + std::string(9, '[') + "\" # {{{{{{{{{\n").find("nested"),
            std::string::npos);
  EXPECT_EQ(messageOf(std::string(64 * 1024 + 1, ' ')),
            "c.yml: the file is 65537 bytes; camera files above 65536 bytes are refused");
}

// The shape of the third input that kept OpenCV 4.6's parser busy for ever (an indented
// dash line and a quoted line holding dashes, found by fuzz_calibration_yaml before the
// reader moved to yaml-cpp) is now an ordinary error, as are variations of it.
TEST(CameraFile, FormerOpenCvHangShapesAreOrdinaryErrors) {
  for (const std::string text :
       {"  -----------\n\"----\"\n", "%YAML:1.0\n---\n  ----\n'----'\n",
        "image_width: 2\n  ------\n\"---- x\"\n", "a:\n  ----\n  \"----\": 1\n"}) {
    EXPECT_THROW((void)tb::parseCameraFile(text, "h.yml"), tb::CameraFileError) << text;
  }
}
