// `cubeplan-cli vpe`: LED-marker pose estimation of image files, and its acceptance bench.
#include "app/vpe_command.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stop_token>

#include "app/plan_command.hpp"
#include "planner/so3.hpp"
#include "scene/atomic_file.hpp"
#include "testbed/camera_file.hpp"
#include "testbed/image.hpp"
#include "testbed/led_pattern.hpp"
#include "testbed/led_tracker.hpp"
#include "testbed/led_trials.hpp"

namespace cubeplan::app {

namespace tb = testbed;

namespace {

const char* kVpeUsage =
    "usage: cubeplan-cli vpe --camera CAMERA.yml --leds LEDS.json --out POSES.csv IMAGE...\n"
    "       cubeplan-cli vpe --bench [--frames N] [--seed S]\n";

bool parseCount(const std::string& text, long long lo, long long& out) {
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || v < lo)
    return false;
  out = v;
  return true;
}

int runVpe(const std::string& cameraPath, const std::string& ledsPath, const std::string& out,
           const std::vector<std::string>& images) {
  tb::CameraModel camera;
  std::vector<tb::LedVehicle> patterns;
  try {
    camera = tb::readCameraFile(cameraPath);
  } catch (const tb::CameraFileError& e) {
    std::fprintf(stderr, "cubeplan-cli: invalid input: %s\n", e.what());
    return kExitInvalidInput;
  }
  try {
    patterns = tb::loadLedPatterns(ledsPath);
  } catch (const tb::LedPatternError& e) {
    std::fprintf(stderr, "cubeplan-cli: invalid input: %s\n", e.what());
    return kExitInvalidInput;
  }
  // The images in the order given, as the tracker's frame source; frame k at time k
  // (the prediction only needs the order).
  std::size_t nextImage = 0;
  tb::LedTracker tracker(camera, patterns, {},
                         [&](std::stop_token) -> std::optional<tb::TimedImage> {
                           if (nextImage >= images.size())
                             return std::nullopt;
                           tb::TimedImage f;
                           f.time = static_cast<double>(nextImage);
                           f.image = tb::readImage(images[nextImage++]);
                           return f;
                         });
  std::ostringstream csv;
  csv << "image,vehicle,found,x,y,z,qw,qx,qy,qz,inliers,rms_px\n";
  csv.precision(10);
  int found = 0, rows = 0;
  try {
    std::stop_source never;
    while (const std::optional<tb::PoseFrame> frame = tracker.next(never.get_token())) {
      const std::string& name = images[static_cast<std::size_t>(frame->time)];
      for (const tb::PoseEstimate& e : frame->poses) {
        ++rows;
        csv << name << ',' << e.vehicle << ',' << (e.found() ? 1 : 0) << ',';
        if (e.found()) {
          ++found;
          const Eigen::Quaterniond q = planner::so3::toQuaternion(e.R);
          csv << e.t.x() << ',' << e.t.y() << ',' << e.t.z() << ',' << q.w() << ',' << q.x() << ','
              << q.y() << ',' << q.z() << ',' << e.inliers << ',' << e.rmsPx << '\n';
          std::printf("%s: %s at (%.4f, %.4f, %.4f) m, %d LEDs, RMS %.2f px, sigma z %.1f mm\n",
                      name.c_str(), e.vehicle.c_str(), e.t.x(), e.t.y(), e.t.z(), e.inliers,
                      e.rmsPx, 1e3 * std::sqrt(e.covariance(5, 5)));
        } else {
          csv << ",,,,,,," << e.inliers << ",\n";
          std::printf("%s: %s: no pose (%s)\n", name.c_str(), e.vehicle.c_str(), e.reason.c_str());
        }
      }
    }
  } catch (const tb::ImageError& e) {
    std::fprintf(stderr, "cubeplan-cli: invalid input: %s\n", e.what());
    return kExitInvalidInput;
  }
  // Like `plan --out DIR`, a missing folder of the output file is created.
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::exists(parent, ec)) {
    std::filesystem::create_directories(parent, ec);
    if (ec) {
      throw scene::FileWriteError(out, "cannot create its folder: " + ec.message());
    }
  }
  scene::writeFileAtomically(out, csv.str());
  std::printf("%d of %d image-vehicle pairs with a pose; wrote %s\n", found, rows, out.c_str());
  return kExitOk;
}

int runBench(long long frames, std::uint64_t seed) {
  bool pass = true;
  auto line = [&](const char* what, double value, double limit, const char* unit) {
    const bool ok = value <= limit;
    pass = pass && ok;
    std::printf("  %-44s %9.4f %-4s (limit %g) %s\n", what, value, unit, limit,
                ok ? "ok" : "MISSED");
  };
  tb::LedTrialOptions o;
  o.frames = static_cast<int>(frames);
  o.seed = seed;
  o.render.centreJitter = 0.3;
  std::printf(
      "LED pose estimation on rendered frames: f = 600 px, 640x480, 8 LEDs within a 10 cm "
      "cube,\n0.3 px noise on each spot centre, 2 DN pixel noise, %lld frames per case, "
      "seed %llu\n",
      frames, static_cast<unsigned long long>(seed));
  o.range = 1.0;
  const tb::LedTrialStats one = tb::runLedTrials(o);
  std::printf("tracking at 1 m (%d/%d frames with a pose):\n", one.found, one.frames);
  line("lateral error RMS, sqrt(ex^2 + ey^2)", one.lateralRms * 1e3, 0.5, "mm");
  line("depth error RMS", one.depthRms * 1e3, 4.0, "mm");
  line("rotation error RMS", one.rotationRmsDeg, 0.5, "deg");
  line("centroid error RMS per axis (isolated spots)", one.centroidRms, 0.05, "px");
  line("tracking frame, median", tb::quantile(one.frameMs, 0.5), 5.0, "ms");
  line("tracking frame, p99", tb::quantile(one.frameMs, 0.99), 5.0, "ms");
  std::printf(
      "  mean NEES %.2f (6 for a consistent covariance; %.2f expected with the\n"
      "  residual-scaled sigma of 8 LEDs)\n",
      one.meanNees, 6.0 * 10.0 / 8.0);
  o.range = 2.0;
  const tb::LedTrialStats two = tb::runLedTrials(o, {2e-3, 15e-3, 1.0});
  std::printf("tracking at 2 m (%d/%d frames with a pose):\n", two.found, two.frames);
  std::printf("  %-44s %9.4f mm\n", "lateral error RMS (no limit)", two.lateralRms * 1e3);
  line("depth error RMS", two.depthRms * 1e3, 15.0, "mm");
  line("rotation error RMS", two.rotationRmsDeg, 1.0, "deg");
  o.range = 1.0;
  o.tracking = false;
  o.patterns = 2;
  o.render.spuriousBlobs = 2;
  o.render.randomOccluded = 1;
  const tb::LedTrialStats cold = tb::runLedTrials(o);
  std::printf(
      "cold start at 1 m, 2 patterns, 2 spurious blobs + 1 occluded LED, random poses "
      "(%d/%d):\n",
      cold.found, cold.frames);
  line("frames without the right vehicle, %", 100.0 * (cold.frames - cold.found) / cold.frames, 1.0,
       "%");
  std::printf("  %-44s %9d\n", "frames with a wrong vehicle found", cold.wrongVehicle);
  pass = pass && cold.wrongVehicle == 0;
  line("lateral error RMS", cold.lateralRms * 1e3, 1.0, "mm");
  line("depth error RMS", cold.depthRms * 1e3, 8.0, "mm");
  line("rotation error RMS", cold.rotationRmsDeg, 1.0, "deg");
  // The combined criterion per frame: the right vehicle and lateral <= 1 mm, |depth| <=
  // 8 mm, rotation <= 1 deg; beside it the same frames solved from their true
  // correspondences (the noise floor of 0.3 px on the LEDs the frame shows).
  int missed = 0, spuriousIn = 0, misassigned = 0, failLat = 0, failDepth = 0, failRot = 0,
      floorToo = 0;
  for (const tb::LedTrialFrame& f : cold.perFrame) {
    if (f.within)
      continue;
    ++missed;
    if (!f.found)
      continue;
    failLat += f.lateral > 2 * 0.5e-3 ? 1 : 0;
    failDepth += std::abs(f.depth) > 2 * 4e-3 ? 1 : 0;
    failRot += f.rotationDeg > 2 * 0.5 ? 1 : 0;
    spuriousIn += f.spuriousInliers > 0 ? 1 : 0;
    misassigned += f.misassigned > 0 ? 1 : 0;
    floorToo += f.oracleWithin ? 0 : 1;
  }
  std::printf("  %-44s %9.1f %%\n", "right vehicle, every error within 2x, frames",
              100.0 * cold.withinTwice);
  std::printf("  %-44s %9.1f %%\n", "  noise floor: same, true correspondences",
              100.0 * cold.oracleWithinTwice);
  std::printf(
      "  the %d frames outside: %d without the right vehicle; of the rest lateral %d, depth "
      "%d,\n  rotation %d over 2x; a spurious blob taken in %d, an LED mis-assigned in %d; %d "
      "outside\n  with the true correspondences too\n",
      missed, cold.frames - cold.found, failLat, failDepth, failRot, spuriousIn, misassigned,
      floorToo);
  line("cold start, median", tb::quantile(cold.frameMs, 0.5), 50.0, "ms");
  line("cold start, p99", tb::quantile(cold.frameMs, 0.99), 50.0, "ms");
  std::printf("times are CPU time of the one thread that runs the tracker; %s\n",
              pass ? "every figure within its limit" : "a figure MISSED its limit");
  return pass ? kExitOk : kExitCheckFailed;
}

}  // namespace

int runVpeCommand(const std::vector<std::string>& args) {
  std::string camera, leds, out;
  std::vector<std::string> images;
  bool bench = false;
  long long frames = 1000, seed = 1;
  std::optional<std::string> frameOption;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::optional<std::string> {
      if (i + 1 >= args.size())
        return std::nullopt;
      return args[++i];
    };
    if (a == "--camera" || a == "--leds" || a == "--out" || a == "--frames" || a == "--seed") {
      const std::optional<std::string> v = value();
      if (!v) {
        std::fprintf(stderr, "cubeplan-cli vpe: %s needs a value\n%s", a.c_str(), kVpeUsage);
        return kExitUsage;
      }
      if (a == "--camera")
        camera = *v;
      else if (a == "--leds")
        leds = *v;
      else if (a == "--out")
        out = *v;
      else if (!parseCount(*v, a == "--frames" ? 10 : 0, a == "--frames" ? frames : seed)) {
        std::fprintf(stderr, "cubeplan-cli: invalid input: %s: expected %s, got '%s'\n", a.c_str(),
                     a == "--frames" ? "a whole number of at least 10" : "a whole number",
                     v->c_str());
        return kExitInvalidInput;
      }
      if (a == "--frames" || a == "--seed")
        frameOption = a;
    } else if (a == "--bench") {
      bench = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "cubeplan-cli vpe: unknown option '%s'\n%s", a.c_str(), kVpeUsage);
      return kExitUsage;
    } else {
      images.push_back(a);
    }
  }
  if (bench) {
    if (!camera.empty() || !leds.empty() || !out.empty() || !images.empty()) {
      std::fprintf(stderr, "cubeplan-cli vpe --bench takes only --frames and --seed\n%s",
                   kVpeUsage);
      return kExitUsage;
    }
    return runBench(frames, static_cast<std::uint64_t>(seed));
  }
  if (frameOption) {
    std::fprintf(stderr, "cubeplan-cli vpe: %s needs --bench\n%s", frameOption->c_str(), kVpeUsage);
    return kExitUsage;
  }
  if (camera.empty() || leds.empty() || out.empty() || images.empty()) {
    std::fputs(kVpeUsage, stderr);
    return kExitUsage;
  }
  return runVpe(camera, leds, out, images);
}

}  // namespace cubeplan::app
