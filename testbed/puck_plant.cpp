#include "testbed/puck_plant.hpp"

#include <cmath>

namespace cubeplan::testbed {

PuckPlant::PuckPlant(std::vector<PuckSimulator> pucks) : pucks_(std::move(pucks)) {}

std::vector<std::uint16_t> PuckPlant::maxThrust(int vehicle) const {
  std::vector<std::uint16_t> out;
  for (const Fan& f : puck(vehicle).config().fans) {
    out.push_back(
        static_cast<std::uint16_t>(std::min(65535.0, std::floor(f.maxThrust / 1e-5 + 1e-6))));
  }
  return out;
}

void PuckPlant::setThrust(int vehicle, std::span<const std::uint16_t> thrust) {
  std::vector<double> newtons(thrust.size());
  for (std::size_t i = 0; i < thrust.size(); ++i) {
    newtons[i] = 1e-5 * thrust[i];
  }
  pucks_.at(static_cast<std::size_t>(vehicle)).setCommand(newtons);
}

void PuckPlant::advanceTo(std::uint64_t tUs) {
  if (!started_) {
    started_ = true;
    lastUs_ = tUs;
    return;
  }
  if (tUs <= lastUs_) {
    return;
  }
  const double dt = 1e-6 * static_cast<double>(tUs - lastUs_);
  lastUs_ = tUs;
  for (auto& p : pucks_) {
    p.step(dt);
  }
}

link::PlanarPose PuckPlant::pose(int vehicle) const {
  const PuckState& s = puck(vehicle).state();
  return {s.x, s.y, s.theta, s.vx, s.vy, s.omega};
}

PuckConfig defaultPuckConfig() {
  planner::Vehicle v;
  v.mass = 1.0;
  v.inertia.z() = 0.006;
  return puckConfigFor(v, planner::ThrusterLayout::airTable());
}

}  // namespace cubeplan::testbed
