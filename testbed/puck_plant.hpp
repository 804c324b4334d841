#pragma once

#include <vector>

#include "testbed/puck_sim.hpp"
#include "testbed/vehicle_link.hpp"

/// The simulated pucks behind the link server: what cubeplan-testbed-sim flies.
namespace cubeplan::testbed {

/// VehiclePlant over PuckSimulators: a vehicle's fan set-points (0.01 mN) become the
/// puck's commands (N), and the server's clock steps the pucks. Not thread-safe (the
/// server's thread drives it).
class PuckPlant final : public link::VehiclePlant {
 public:
  explicit PuckPlant(std::vector<PuckSimulator> pucks);
  int vehicleCount() const override { return static_cast<int>(pucks_.size()); }
  std::vector<std::uint16_t> maxThrust(int vehicle) const override;
  void setThrust(int vehicle, std::span<const std::uint16_t> thrust) override;
  void advanceTo(std::uint64_t tUs) override;
  link::PlanarPose pose(int vehicle) const override;
  const PuckSimulator& puck(int vehicle) const {
    return pucks_.at(static_cast<std::size_t>(vehicle));
  }

 private:
  std::vector<PuckSimulator> pucks_;
  std::uint64_t lastUs_ = 0;
  bool started_ = false;
};

/// The default simulated vehicle: the six-fan air-table layout (ThrusterLayout::airTable)
/// on a 1 kg puck with J_z = 0.006 kg·m², fan lag 50 ms, 0.01 mN quantum, no noise.
PuckConfig defaultPuckConfig();

}  // namespace cubeplan::testbed
