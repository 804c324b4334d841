#include "testbed/camera_view_session.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <system_error>

#include "planner/so3.hpp"
#include "testbed/camera_file.hpp"
#include "testbed/led_trials.hpp"
#include "testbed/video_source.hpp"

namespace cubeplan::testbed {

namespace {

namespace fs = std::filesystem;
namespace so3 = planner::so3;
using Clock = std::chrono::steady_clock;

constexpr double kDeg = 180.0 / std::numbers::pi;

CameraViewVehicle describe(const CameraModel& camera, const PoseEstimate& e,
                           const LedVehicleMatch& match, const LedVehicle& pattern) {
  CameraViewVehicle v;
  v.estimate = e;
  v.spotOfLed = match.spotOfLed;
  v.tracked = match.tracked;
  if (!e.found())
    return v;
  v.reprojected = match.reprojected;
  v.rollPitchYawDeg = rollPitchYaw(e.R) * kDeg;
  for (int k = 0; k < 3; ++k) {
    v.sigmaAttitudeDeg[k] = std::sqrt(std::max(0.0, e.covariance(k, k))) * kDeg;
    v.sigmaPositionMm[k] = std::sqrt(std::max(0.0, e.covariance(k + 3, k + 3))) * 1e3;
  }
  // Each LED's pixel covariance J Σ Jᵀ through the pinhole projection (J with respect to
  // [δθ; δt], as the tracker's covariance is defined).
  const Eigen::Matrix3d& K = camera.K;
  for (const Eigen::Vector3d& led : pattern.leds) {
    const Eigen::Vector3d rx = e.R * led;
    const Eigen::Vector3d p = rx + e.t;
    CameraViewVehicle::Ellipse ellipse;
    if (p.z() > 1e-6) {
      const double z = p.z();
      Eigen::Matrix<double, 2, 3> dudp;
      dudp << K(0, 0) / z, K(0, 1) / z, -(K(0, 0) * p.x() + K(0, 1) * p.y()) / (z * z), 0.0,
          K(1, 1) / z, -K(1, 1) * p.y() / (z * z);
      Eigen::Matrix<double, 3, 6> dpdx;
      dpdx << -so3::hat(rx), Eigen::Matrix3d::Identity();
      const Eigen::Matrix<double, 2, 6> J = dudp * dpdx;
      const Eigen::Matrix2d S = J * e.covariance * J.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(S);
      ellipse.a = std::sqrt(std::max(0.0, eig.eigenvalues()[1]));
      ellipse.b = std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
      ellipse.angle = std::atan2(eig.eigenvectors()(1, 1), eig.eigenvectors()(0, 1));
    }
    v.ellipses.push_back(ellipse);
  }
  return v;
}

}  // namespace

Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

CameraPose rendererPose(std::uint64_t seed, double time) {
  std::mt19937_64 rng(seed);
  std::array<double, 6> phase{};
  for (double& p : phase)
    p = 2.0 * std::numbers::pi * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  CameraPose pose;
  pose.t = Eigen::Vector3d(0.10 * std::sin(0.7 * time + phase[0]),
                           0.07 * std::sin(0.5 * time + phase[1]),
                           1.0 + 0.05 * std::sin(0.3 * time + phase[2]));
  pose.R = so3::exp(Eigen::Vector3d(0.25 * std::sin(0.4 * time + phase[3]),
                                    0.20 * std::sin(0.33 * time + phase[4]),
                                    0.40 * std::sin(0.25 * time + phase[5])));
  return pose;
}

struct CameraViewSession::State {
  CameraModel camera = trialCamera();
  std::string cameraLabel = "trial camera (built in)";
  std::vector<LedVehicle> patterns = trialPatterns(2);
  std::string patternsLabel = "trial patterns (built in)";
  std::unique_ptr<LedTracker> tracker = std::make_unique<LedTracker>(camera, patterns);

  CameraViewSource source = CameraViewSource::None;
  std::string sourceLabel;
  bool playing = false;
  std::vector<std::string> folder;
  int folderIndex = -1;
  std::unique_ptr<VideoSource> live;
  Clock::time_point liveStart;
  std::uint64_t seed = 1;
  double interval = 1.0 / 30.0;
  Clock::time_point nextFrame = Clock::now();
  long frames = 0;
  double lastTime = -1.0;

  // What is on show.
  std::shared_ptr<const Image> image;
  std::string frameLabel;
  double time = 0.0;
  LedDetection detection;
  std::vector<CameraViewVehicle> vehicles;
  std::string status = "no source";
  std::vector<std::string> errors;
  std::uint64_t serial = 0;

  bool rebuildTracker(CameraModel c, std::vector<LedVehicle> p, const std::string& what) {
    try {
      auto t = std::make_unique<LedTracker>(c, p);
      tracker = std::move(t);
    } catch (const std::exception& e) {
      errors.push_back(what + ": " + e.what());
      return false;
    }
    camera = std::move(c);
    patterns = std::move(p);
    return true;
  }

  void clearFrame() {
    image.reset();
    frameLabel.clear();
    detection = {};
    vehicles.clear();
  }

  void closeSource() {
    live.reset();
    folder.clear();
    folderIndex = -1;
    source = CameraViewSource::None;
    sourceLabel.clear();
    playing = false;
  }

  /// Tracks `frame` taken at `t` (s); a time that does not increase restarts the tracks.
  void process(std::shared_ptr<const Image> frame, double t, std::string label,
               std::optional<CameraPose> truth = std::nullopt) {
    if (!(t > lastTime))
      tracker->reset();
    lastTime = t;
    const LedTrackResult r = tracker->process(*frame, t);
    image = std::move(frame);
    frameLabel = std::move(label);
    time = t;
    ++frames;
    detection = r.detection;
    vehicles.clear();
    int found = 0;
    for (std::size_t v = 0; v < patterns.size(); ++v) {
      vehicles.push_back(describe(camera, r.frame.poses[v], r.matches[v], patterns[v]));
      if (v == 0 && truth)
        vehicles.back().truth = truth;
      found += r.frame.poses[v].found() ? 1 : 0;
    }
    status = frameLabel + ": " + std::to_string(detection.spots.size()) + " spots, " +
             std::to_string(found) + " of " + std::to_string(patterns.size()) +
             " vehicles with a pose";
  }

  void showFolderImage() {
    const std::string& path = folder[static_cast<std::size_t>(folderIndex)];
    try {
      process(std::make_shared<const Image>(readImage(path)), folderIndex,
              fs::path(path).filename().string());
    } catch (const ImageError& e) {
      errors.push_back(e.what());
      playing = false;
    }
  }

  void renderFrame() {
    const double t = static_cast<double>(frames) * interval;
    const CameraPose truth = rendererPose(seed, t);
    std::vector<CameraPose> poses(patterns.size());
    // Only the first vehicle is in view: the others are put behind the camera.
    for (std::size_t v = 1; v < poses.size(); ++v)
      poses[v].t = Eigen::Vector3d(0, 0, -1);
    poses[0] = truth;
    LedRenderOptions o;
    o.seed = seed + static_cast<std::uint64_t>(frames);
    o.centreJitter = 0.1;
    LedRendering r = renderLeds(camera, patterns, poses, o);
    process(std::make_shared<const Image>(std::move(r.image)), t,
            "frame " + std::to_string(frames + 1), truth);
  }

  void grabLive() {
    std::optional<Image> frame;
    try {
      frame = live->read();
    } catch (const VideoSourceError& e) {
      errors.push_back(e.what());
    }
    if (!frame) {
      if (live->framesRead() == 0)
        errors.push_back("camera '" + sourceLabel + "': no frames");
      status = "camera '" + sourceLabel + "' closed after " + std::to_string(live->framesRead()) +
               " frames (end of the stream)";
      live.reset();
      playing = false;
      return;
    }
    const double t = std::chrono::duration<double>(Clock::now() - liveStart).count();
    process(std::make_shared<const Image>(std::move(*frame)), t,
            "camera frame " + std::to_string(live->framesRead()));
  }

  // One frame of a playing source.
  void tick() {
    switch (source) {
      case CameraViewSource::Live:
        if (live)
          grabLive();
        break;
      case CameraViewSource::Renderer:
        renderFrame();
        break;
      case CameraViewSource::Folder:
        if (folderIndex + 1 < static_cast<int>(folder.size())) {
          ++folderIndex;
          showFolderImage();
        } else {
          playing = false;
          status = "end of the folder";
        }
        break;
      default:
        playing = false;
    }
  }

  CameraViewSnapshot snapshot() const {
    CameraViewSnapshot s;
    s.serial = serial;
    s.camera = camera;
    s.cameraLabel = cameraLabel;
    s.patterns = patterns;
    s.patternsLabel = patternsLabel;
    s.source = source;
    s.sourceLabel = sourceLabel;
    s.playing = playing;
    s.folderIndex = folderIndex;
    s.folderCount = static_cast<int>(folder.size());
    s.image = image;
    s.frameLabel = frameLabel;
    s.time = time;
    s.frames = frames;
    s.detection = detection;
    s.vehicles = vehicles;
    s.status = status;
    s.errors = errors;
    return s;
  }
};

CameraViewSession::CameraViewSession(std::function<void()> onSnapshot)
    : onSnapshot_(std::move(onSnapshot)), state_(std::make_unique<State>()) {
  mailbox_.publish(std::make_shared<const CameraViewSnapshot>(state_->snapshot()));
  worker_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

CameraViewSession::~CameraViewSession() {
  worker_.request_stop();
  mailbox_.wake();
  if (worker_.joinable())
    worker_.join();
}

std::shared_ptr<const CameraViewSnapshot> CameraViewSession::snapshot() const {
  return mailbox_.latest();
}

void CameraViewSession::run(std::stop_token stop) {
  State& s = *state_;
  while (!stop.stop_requested()) {
    // A live camera grabs between commands; a played folder or the renderer waits for a
    // command until its next frame is due; otherwise wait for a command.
    const bool live = s.playing && s.source == CameraViewSource::Live;
    const std::optional<Mailbox::Command> command =
        mailbox_.take(stop, /*wait=*/!live, s.playing ? std::optional(s.nextFrame) : std::nullopt);
    if (stop.stop_requested())
      break;
    const bool frameDue = !command && s.playing && (live || Clock::now() >= s.nextFrame);
    if (command) {
      (*command)(s);
    } else if (frameDue) {
      s.nextFrame = std::max(s.nextFrame + std::chrono::duration_cast<Clock::duration>(
                                               std::chrono::duration<double>(s.interval)),
                             Clock::now());
      s.tick();
    } else {
      continue;
    }
    ++s.serial;
    mailbox_.publish(std::make_shared<const CameraViewSnapshot>(s.snapshot()));
    if (onSnapshot_)
      onSnapshot_();
  }
}

void CameraViewSession::loadCamera(const std::string& path) {
  post([path](State& s) {
    CameraModel c;
    try {
      c = readCameraFile(path);
    } catch (const CameraFileError& e) {
      s.errors.push_back(e.what());
      return;
    }
    if (s.rebuildTracker(c, s.patterns, path)) {
      s.cameraLabel = path;
      s.status = "camera " + path + ": " + std::to_string(c.width) + "x" +
                 std::to_string(c.height) + ", fx " + std::to_string(c.K(0, 0)) + " px";
      s.lastTime = -1.0;
    }
  });
}

void CameraViewSession::loadPatterns(const std::string& path) {
  post([path](State& s) {
    std::vector<LedVehicle> p;
    try {
      p = loadLedPatterns(path);
    } catch (const LedPatternError& e) {
      s.errors.push_back(e.what());
      return;
    }
    if (s.rebuildTracker(s.camera, p, path)) {
      s.patternsLabel = path;
      s.status = "LED patterns " + path + ": " + std::to_string(p.size()) + " vehicles";
      s.vehicles.clear();
      s.lastTime = -1.0;
    }
  });
}

void CameraViewSession::openImage(const std::string& path) {
  post([path](State& s) {
    std::shared_ptr<const Image> image;
    try {
      image = std::make_shared<const Image>(readImage(path));
    } catch (const ImageError& e) {
      s.errors.push_back(e.what());
      return;
    }
    s.closeSource();
    s.source = CameraViewSource::ImageFile;
    s.sourceLabel = path;
    s.frames = 0;
    s.lastTime = -1.0;
    s.process(std::move(image), 0.0, fs::path(path).filename().string());
  });
}

void CameraViewSession::openFolder(const std::string& path) {
  post([path](State& s) {
    std::error_code ec;
    if (!fs::is_directory(path, ec)) {
      s.errors.push_back(path + ": not a folder");
      return;
    }
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(path, ec))
      if (e.is_regular_file() && isImageFile(e.path().string()))
        files.push_back(e.path().string());
    if (files.empty()) {
      s.errors.push_back(path + ": the folder holds no image files");
      return;
    }
    std::sort(files.begin(), files.end());
    s.closeSource();
    s.source = CameraViewSource::Folder;
    s.sourceLabel = path;
    s.folder = std::move(files);
    s.folderIndex = 0;
    s.frames = 0;
    s.lastTime = -1.0;
    s.showFolderImage();
  });
}

void CameraViewSession::openLive(const std::string& source) {
  post([source](State& s) {
    std::unique_ptr<VideoSource> live;
    try {
      live = std::make_unique<VideoSource>(source);
    } catch (const VideoSourceError& e) {
      s.errors.push_back(e.what());
      return;
    }
    s.closeSource();
    s.clearFrame();
    s.source = CameraViewSource::Live;
    s.sourceLabel = source;
    s.live = std::move(live);
    s.liveStart = Clock::now();
    s.playing = true;
    s.frames = 0;
    s.lastTime = -1.0;
    s.status = "camera '" + source + "' open";
  });
}

void CameraViewSession::openRenderer(std::uint64_t seed) {
  post([seed](State& s) {
    s.closeSource();
    s.source = CameraViewSource::Renderer;
    s.seed = seed;
    s.sourceLabel = "renderer, seed " + std::to_string(seed);
    s.frames = 0;
    s.lastTime = -1.0;
    s.playing = true;
    s.nextFrame = Clock::now();
    s.status =
        "renderer: " + s.patterns.front().name + " on a path of seed " + std::to_string(seed);
  });
}

void CameraViewSession::step(int delta) {
  post([delta](State& s) {
    if (s.source == CameraViewSource::Folder && !s.folder.empty()) {
      s.playing = false;
      const int index = std::clamp(s.folderIndex + delta, 0, static_cast<int>(s.folder.size()) - 1);
      if (index != s.folderIndex) {
        s.folderIndex = index;
        s.showFolderImage();
      }
    } else if (s.source == CameraViewSource::Renderer) {
      s.playing = false;
      if (delta > 0)
        for (int k = 0; k < delta; ++k)
          s.renderFrame();
    }
  });
}

void CameraViewSession::setPlaying(bool playing) {
  post([playing](State& s) {
    if (s.source == CameraViewSource::Folder || s.source == CameraViewSource::Renderer) {
      s.playing = playing;
      s.nextFrame = Clock::now();
    }
  });
}

void CameraViewSession::setFrameInterval(double seconds) {
  post([seconds](State& s) {
    if (seconds > 0 && std::isfinite(seconds))
      s.interval = seconds;
  });
}

void CameraViewSession::closeSource() {
  post([](State& s) {
    s.closeSource();
    s.status = "no source";
  });
}

}  // namespace cubeplan::testbed
