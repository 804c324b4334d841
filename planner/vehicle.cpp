#include "planner/vehicle.hpp"

#include <string>

#include "planner/errors.hpp"

namespace cubeplan::planner {

void Vehicle::validate(const char* prefix) const {
  const std::string p(prefix);
  requirePositive(mass, p + ".mass");
  const char* axes[3] = {"[0]", "[1]", "[2]"};
  for (int i = 0; i < 3; ++i) {
    requirePositive(inertia[i], p + ".inertia" + axes[i]);
    requirePositive(size[i], p + ".size" + axes[i]);
  }
  for (int i = 0; i < 3; ++i) {
    const double a = inertia[(i + 1) % 3];
    const double b = inertia[(i + 2) % 3];
    if (inertia[i] > (a + b) * (1.0 + 1e-12)) {
      throw InvalidInput(p + ".inertia", "principal moments violate the triangle inequality (J" +
                                             std::string(1, "xyz"[i]) + " > sum of the other two)");
    }
  }
}

}  // namespace cubeplan::planner
