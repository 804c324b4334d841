#include "testbed/calibration_session.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "testbed/video_source.hpp"

namespace cubeplan::testbed {

namespace {

namespace fs = std::filesystem;

double meanMotion(const Detection& a, const Detection& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.points.size(); ++i)
    sum += (a.points[i] - b.points[i]).norm();
  return sum / static_cast<double>(std::max<std::size_t>(1, a.points.size()));
}

}  // namespace

struct CalibrationSession::State {
  Board board;
  CalibrationFlags flags;
  StillRule still;
  int maxLiveViews = kInteractiveMaxFrames;
  std::vector<CalibrationView> views;
  std::optional<CalibrationResult> result;
  std::string problem;
  std::shared_ptr<const Image> current;
  std::shared_ptr<const Image> currentUndistorted;
  Detection currentDetection;
  std::string currentLabel;
  int selected = -1;
  std::unique_ptr<VideoSource> camera;
  std::string cameraSource;
  long framesRead = 0;
  int stillFrames = 0;
  Detection previous;
  std::string status = "no views yet";
  std::vector<std::string> errors;
  std::vector<std::string> droppedViews;
  std::uint64_t serial = 0;
  std::stop_token stop;  // the worker's: long commands stop between images

  void undistortCurrent() {
    currentUndistorted.reset();
    if (result && current && current->width == result->camera.width &&
        current->height == result->camera.height)
      currentUndistorted = std::make_shared<const Image>(undistort(*current, result->camera));
  }

  void recalibrate() {
    result.reset();
    problem.clear();
    if (views.size() < 3) {
      problem = std::to_string(views.size()) + " views: at least 3 are needed to calibrate";
    } else {
      std::vector<Detection> d;
      for (const auto& v : views)
        d.push_back(v.detection);
      try {
        result = calibrate(d, board, flags);
      } catch (const CalibrationError& e) {
        problem = e.what();
      }
    }
    undistortCurrent();
  }

  void show(int index) {
    if (index < 0 || index >= static_cast<int>(views.size())) {
      selected = -1;
      current.reset();
      currentDetection = {};
      currentLabel.clear();
    } else {
      const CalibrationView& v = views[static_cast<std::size_t>(index)];
      selected = index;
      current = v.image;
      currentDetection = v.detection;
      currentLabel = v.label;
    }
    undistortCurrent();
  }

  CalibrationSnapshot snapshot(bool busy) const {
    CalibrationSnapshot s;
    s.serial = serial;
    s.board = board;
    s.flags = flags;
    s.views = views;
    s.result = result;
    s.calibrationProblem = problem;
    std::vector<Detection> d;
    std::vector<ViewMetrics> m;
    for (const auto& v : views) {
      d.push_back(v.detection);
      m.push_back(v.metrics);
    }
    s.coverage = coverage(d);
    s.ros = rosProgress(m);
    s.rosVerdict = rosVerdict(s.ros);
    if (result)
      s.interactiveVerdict = interactiveCalibrationVerdict(*result, s.coverage);
    s.current = current;
    s.currentUndistorted = currentUndistorted;
    s.currentDetection = currentDetection;
    s.currentLabel = currentLabel;
    s.selectedView = selected;
    s.cameraOpen = camera != nullptr;
    s.cameraSource = cameraSource;
    s.busy = busy;
    s.status = status;
    s.errors = errors;
    s.droppedViews = droppedViews;
    return s;
  }

  void addImage(std::shared_ptr<const Image> image, const std::string& label) {
    Detection d = detectBoard(*image, board);
    current = image;
    currentDetection = d;
    currentLabel = label;
    selected = -1;
    if (!d.found) {
      errors.push_back(label + ": no " + std::to_string(board.width) + "x" +
                       std::to_string(board.height) + " board found");
      return;
    }
    if (!views.empty() && (image->width != views.front().image->width ||
                           image->height != views.front().image->height)) {
      errors.push_back(
          label + ": " + std::to_string(image->width) + "x" + std::to_string(image->height) +
          ", the other views are " + std::to_string(views.front().image->width) + "x" +
          std::to_string(views.front().image->height) + " (one camera, one image size)");
      return;
    }
    CalibrationView v{label, std::move(image), d, viewMetrics(d, board)};
    views.push_back(std::move(v));
    selected = static_cast<int>(views.size()) - 1;
  }

  void grabFrame() {
    std::optional<Image> frame;
    try {
      frame = camera->read();
    } catch (const VideoSourceError& e) {
      errors.push_back(e.what());
    }
    if (!frame) {
      if (framesRead == 0)
        errors.push_back("camera '" + cameraSource + "': no frames");
      status = "camera '" + cameraSource + "' closed after " + std::to_string(framesRead) +
               " frames (end of the stream)";
      camera.reset();
      return;
    }
    ++framesRead;
    auto image = std::make_shared<const Image>(std::move(*frame));
    Detection d = detectBoard(*image, board);
    current = image;
    currentDetection = d;
    currentLabel = "camera frame " + std::to_string(framesRead);
    selected = -1;
    currentUndistorted.reset();
    const bool sameBoard = d.found && previous.found && previous.points.size() == d.points.size() &&
                           previous.imageWidth == d.imageWidth;
    if (sameBoard && meanMotion(d, previous) < still.pixels)
      ++stillFrames;
    else
      stillFrames = d.found ? 1 : 0;
    previous = d;
    if (!d.found) {
      status = "live: no board in view";
    } else if (stillFrames < still.frames) {
      status = "live: board found; hold it still to capture";
    } else {
      std::vector<ViewMetrics> kept;
      for (const auto& v : views)
        kept.push_back(v.metrics);
      const ViewMetrics m = viewMetrics(d, board);
      if (!views.empty() && (image->width != views.front().image->width ||
                             image->height != views.front().image->height)) {
        status = "live: the camera's image size differs from the views'";
      } else if (!isNovelView(m, kept)) {
        status = "live: board still, but too close to a kept view (move or tilt it)";
      } else {
        views.push_back({currentLabel, image, d, m});
        selected = static_cast<int>(views.size()) - 1;
        stillFrames = 0;
        status = "live: captured " + currentLabel + " (" + std::to_string(views.size()) + " views)";
        recalibrate();
        if (static_cast<int>(views.size()) > maxLiveViews && result) {
          std::vector<Detection> d;
          for (const auto& v : views)
            d.push_back(v.detection);
          const std::size_t worst = interactiveWorstView(*result, d);
          const std::string label = views[worst].label;
          views.erase(views.begin() + static_cast<std::ptrdiff_t>(worst));
          droppedViews.push_back(label);
          selected = static_cast<int>(views.size()) - 1;
          status += "; above " + std::to_string(maxLiveViews) + " views, dropped " + label +
                    " (interactive-calibration's worst view)";
          recalibrate();
        }
      }
    }
    if (!currentUndistorted)
      undistortCurrent();
  }
};

CalibrationSession::CalibrationSession(std::function<void()> onSnapshot)
    : onSnapshot_(std::move(onSnapshot)), state_(std::make_unique<State>()) {
  mailbox_.publish(std::make_shared<const CalibrationSnapshot>(state_->snapshot(false)));
  worker_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

CalibrationSession::~CalibrationSession() {
  worker_.request_stop();
  mailbox_.wake();
  if (worker_.joinable())
    worker_.join();
}

std::shared_ptr<const CalibrationSnapshot> CalibrationSession::snapshot() const {
  return mailbox_.latest();
}

void CalibrationSession::run(std::stop_token stop) {
  State& s = *state_;
  s.stop = stop;
  while (!stop.stop_requested()) {
    // A live camera grabs between commands; otherwise wait for one.
    const std::optional<Mailbox::Command> command = mailbox_.take(stop, /*wait=*/!s.camera);
    if (stop.stop_requested())
      break;
    if (command)
      (*command)(s);
    else if (s.camera)
      s.grabFrame();
    else
      continue;
    ++s.serial;
    mailbox_.publish(std::make_shared<const CalibrationSnapshot>(s.snapshot(mailbox_.busy())));
    if (onSnapshot_)
      onSnapshot_();
  }
}

void CalibrationSession::addFiles(std::vector<std::string> paths) {
  post([paths = std::move(paths)](State& s) {
    std::vector<std::string> files;
    for (const auto& p : paths) {
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::vector<std::string> inside;
        for (const auto& e : fs::directory_iterator(p, ec))
          if (e.is_regular_file() && isImageFile(e.path().string()))
            inside.push_back(e.path().string());
        if (inside.empty())
          s.errors.push_back(p + ": the folder holds no image files");
        std::sort(inside.begin(), inside.end());
        files.insert(files.end(), inside.begin(), inside.end());
      } else {
        files.push_back(p);
      }
    }
    const std::size_t before = s.views.size();
    for (const auto& f : files) {
      if (s.stop.stop_requested())
        return;
      std::error_code missing;
      if (!fs::exists(f, missing)) {
        s.errors.push_back(f + ": missing (no such file)");
        continue;
      }
      try {
        s.addImage(std::make_shared<const Image>(readImage(f)), fs::path(f).filename().string());
      } catch (const ImageError& e) {
        s.errors.push_back(e.what());
      } catch (const CalibrationError& e) {
        s.errors.push_back(f + ": " + e.what());
      }
    }
    s.status = "added " + std::to_string(s.views.size() - before) + " of " +
               std::to_string(files.size()) + " images";
    s.recalibrate();
  });
}

void CalibrationSession::dropView(std::size_t index) {
  post([index](State& s) {
    if (index >= s.views.size())
      return;
    s.status = "dropped " + s.views[index].label;
    s.views.erase(s.views.begin() + static_cast<std::ptrdiff_t>(index));
    s.show(std::min<int>(static_cast<int>(index), static_cast<int>(s.views.size()) - 1));
    s.recalibrate();
  });
}

void CalibrationSession::selectView(std::size_t index) {
  post([index](State& s) { s.show(static_cast<int>(index)); });
}

void CalibrationSession::clear() {
  post([](State& s) {
    s.views.clear();
    s.show(-1);
    s.status = "no views yet";
    s.recalibrate();
  });
}

void CalibrationSession::setBoard(const Board& board) {
  post([board](State& s) {
    try {
      validateBoard(board);
    } catch (const CalibrationError& e) {
      s.errors.push_back(e.what());
      return;
    }
    s.board = board;
    std::vector<CalibrationView> kept;
    for (auto& v : s.views) {
      if (s.stop.stop_requested())
        return;
      v.detection = detectBoard(*v.image, board);
      if (!v.detection.found) {
        s.errors.push_back(v.label + ": no " + std::to_string(board.width) + "x" +
                           std::to_string(board.height) + " board found (view dropped)");
        continue;
      }
      v.metrics = viewMetrics(v.detection, board);
      kept.push_back(std::move(v));
    }
    s.views = std::move(kept);
    s.previous = {};
    s.show(s.views.empty() ? -1 : 0);
    s.status = "board " + std::to_string(board.width) + "x" + std::to_string(board.height);
    s.recalibrate();
  });
}

void CalibrationSession::setFlags(const CalibrationFlags& flags) {
  post([flags](State& s) {
    s.flags = flags;
    s.status = "flags: " + (flags.names().empty() ? std::string("none") : flags.names());
    s.recalibrate();
  });
}

void CalibrationSession::setStillRule(const StillRule& rule) {
  post([rule](State& s) { s.still = rule; });
}

void CalibrationSession::setMaxLiveViews(int views) {
  post([views](State& s) { s.maxLiveViews = std::max(3, views); });
}

void CalibrationSession::openCamera(const std::string& source) {
  post([source](State& s) {
    std::unique_ptr<VideoSource> cam;
    try {
      cam = std::make_unique<VideoSource>(source);
    } catch (const VideoSourceError& e) {
      s.errors.push_back(e.what());
      return;
    }
    s.camera = std::move(cam);
    s.cameraSource = source;
    s.framesRead = 0;
    s.stillFrames = 0;
    s.previous = {};
    s.status = "live: camera '" + source + "' open";
  });
}

void CalibrationSession::closeCamera() {
  post([](State& s) {
    if (s.camera)
      s.status = "camera '" + s.cameraSource + "' closed";
    s.camera.reset();
  });
}

}  // namespace cubeplan::testbed
