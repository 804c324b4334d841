#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "planner/errors.hpp"
#include "planner/thrusters.hpp"
#include "testbed/ground_station.hpp"
#include "testbed/minimum_thrust_modulator.hpp"

namespace {

using cubeplan::planner::InvalidInput;
using cubeplan::planner::ThrusterLayout;
using namespace cubeplan::testbed;
using cubeplan::testbed::link::SequenceCommandSource;

// The air table's fans: 1 mN minimum, 10 mN maximum; commands at 10 Hz as commands.csv.
constexpr double kMin = 1e-3;
constexpr double kMax = 1e-2;
constexpr double kPeriod = 0.1;

TEST(MinimumThrustModulator, DeliversTheCommandedImpulseToWithinOneMinimumImpulseBit) {
  // Three fans: mostly sub-minimum commands (as a fuel-optimal plan's), some above the
  // minimum, some zero; a fan without a minimum passes everything through.
  const std::vector<double> minimum{kMin, kMin, 0.0};
  MinimumThrustModulator m(minimum, {kMax, kMax, kMax}, kPeriod);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> low(0.0, 1.5 * kMin), any(0.0, kMax);
  std::vector<double> commanded(3, 0.0), delivered(3, 0.0);
  int fired = 0;
  for (int k = 0; k < 2000; ++k) {
    const std::vector<double> c{low(rng), k % 7 == 0 ? any(rng) : (k % 3 == 0 ? 0.0 : low(rng)),
                                low(rng)};
    const std::vector<double> u = m.next(c);
    ASSERT_EQ(u.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_FALSE(u[i] > 0.0 && u[i] < minimum[i]) << "fan " << i << " step " << k << ": " << u[i];
      EXPECT_LE(u[i], kMax);
      commanded[i] += c[i] * kPeriod;
      delivered[i] += u[i] * kPeriod;
      // At every step, not only at the end: the balance is the only impulse held back.
      EXPECT_LE(std::abs(delivered[i] - commanded[i]), minimum[i] * kPeriod + 1e-15)
          << "fan " << i << " step " << k;
      EXPECT_NEAR(commanded[i] - delivered[i], m.balance()[i], 1e-12);
      fired += (i == 0 && u[i] == kMin && c[i] < kMin) ? 1 : 0;
    }
  }
  EXPECT_GT(fired, 100);  // sub-minimum commands were flown, not dropped
  EXPECT_DOUBLE_EQ(delivered[2], commanded[2]);
}

TEST(MinimumThrustModulator, AConstantSubMinimumCommandFiresTheMatchingFraction) {
  MinimumThrustModulator m({kMin}, {kMax}, kPeriod);
  const std::vector<double> c{0.3e-3};  // 30 % of the minimum
  int on = 0;
  for (int k = 0; k < 100; ++k) {
    const double u = m.next(c)[0];
    EXPECT_TRUE(u == 0.0 || u == kMin) << u;
    on += u > 0.0 ? 1 : 0;
  }
  EXPECT_NEAR(on, 30, 1);
  // Above the maximum: delivered at the maximum; entries beyond the fans pass through.
  const std::vector<double> u = m.next(std::vector<double>{0.02, -0.5});
  EXPECT_DOUBLE_EQ(u[0], kMax);
  EXPECT_DOUBLE_EQ(u[1], -0.5);
  m.reset();
  EXPECT_EQ(m.balance()[0], 0.0);
}

TEST(MinimumThrustModulator, ForLayoutUsesTheThrustersLimitsAndRejectsBadInput) {
  const ThrusterLayout layout = ThrusterLayout::airTable();
  const MinimumThrustModulator m = MinimumThrustModulator::forLayout(layout, kPeriod);
  ASSERT_EQ(m.fanCount(), layout.thrusters().size());
  const std::vector<double> minimum = minimumThrusts(layout);
  ASSERT_EQ(minimum.size(), layout.thrusters().size());
  for (std::size_t i = 0; i < minimum.size(); ++i) {
    EXPECT_DOUBLE_EQ(minimum[i], layout.thrusters()[i].minThrust);
  }
  const auto field = [](auto make) {
    try {
      make();
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(field([] { MinimumThrustModulator({kMin}, {kMax}, 0.0); }).find("period"),
            std::string::npos);
  EXPECT_NE(field([] { MinimumThrustModulator({-kMin}, {kMax}, kPeriod); }).find("minimum_thrust"),
            std::string::npos);
  EXPECT_NE(field([] { MinimumThrustModulator({kMin}, {kMin / 2}, kPeriod); }).find("maximum"),
            std::string::npos);
  EXPECT_NE(field([] { MinimumThrustModulator({kMin}, {}, kPeriod); }).find("maximum"),
            std::string::npos);
}

TEST(SequenceCommandSource, ModulatesSubMinimumSetPointsForTheFansMinimum) {
  // Two fans at 10 Hz, set-points in 0.01 mN: fan 0 at 0.25 mN throughout, fan 1 at 2 mN
  // (above the 1 mN minimum) and 0.6 mN alternately.
  std::vector<double> times;
  std::vector<std::vector<std::uint16_t>> rows;
  for (int k = 0; k <= 40; ++k) {
    times.push_back(0.1 * k);
    rows.push_back({25, static_cast<std::uint16_t>(k % 2 == 0 ? 200 : 60)});
  }
  SequenceCommandSource s(times, rows);
  EXPECT_THROW(s.modulateMinimumThrust({kMin}), InvalidInput);
  s.modulateMinimumThrust({kMin, kMin});
  std::vector<double> commanded(2, 0.0), delivered(2, 0.0);
  for (std::size_t k = 0; k + 1 < times.size(); ++k) {
    for (std::size_t i = 0; i < 2; ++i) {
      const std::uint16_t v = s.thrust()[k][i];
      EXPECT_TRUE(v == 0 || v >= 100) << "row " << k << " fan " << i << ": " << v;
      commanded[i] += 1e-5 * rows[k][i] * 0.1;
      delivered[i] += 1e-5 * v * 0.1;
    }
    EXPECT_EQ(s.thrust()[k][1] == 200, k % 2 == 0);  // above the minimum: as commanded
  }
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LE(std::abs(delivered[i] - commanded[i]), kMin * 0.1 + 1e-12) << "fan " << i;
  }
  // What the link streams is the modulated sequence.
  EXPECT_EQ(*s.next(0.0, std::nullopt), s.thrust()[0]);
  EXPECT_EQ(*s.next(0.1, std::nullopt), s.thrust()[1]);
}

}  // namespace
