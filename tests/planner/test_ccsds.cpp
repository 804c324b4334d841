#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "planner/ccsds.hpp"
#include "planner/dynamics.hpp"
#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cp = cubeplan::planner;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

cp::CcsdsMetadata metadata(cp::CcsdsFrame frame = cp::CcsdsFrame::RswRotating) {
  cp::CcsdsMetadata m;
  m.objectName = "TESTSAT";
  m.objectId = "UNKNOWN";
  m.centerName = "SERVICER";
  m.creationDate = "2025-06-01T12:00:00";
  m.frame = frame;
  return m;
}

// A smooth test motion: positions of metres, velocities of cm/s, a tumbling attitude.
void samples(std::vector<double>& t, std::vector<cp::State>& s, int n = 51) {
  t.clear();
  s.clear();
  for (int k = 0; k < n; ++k) {
    const double tk = 0.1 * k;
    cp::State st;
    st.x = Vector3d(1.0 + 0.3 * std::sin(tk), -0.25 * tk, 0.2 * std::cos(0.5 * tk));
    st.v = Vector3d(0.3 * std::cos(tk), -0.25, -0.1 * std::sin(0.5 * tk));
    st.R = cp::so3::exp(Vector3d(0.3 * tk, -0.2 * tk, 0.5 + 0.1 * tk));
    st.w = Vector3d(0.01 * tk, -0.02, 0.03);
    t.push_back(tk);
    s.push_back(st);
  }
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    out.push_back(l);
  }
  return out;
}

// Numbers of the data line that starts with `tag` (the tag itself dropped).
std::vector<double> dataLine(const std::string& text, const std::string& tag) {
  for (const std::string& l : lines(text)) {
    if (l.rfind(tag, 0) == 0) {
      std::istringstream in(l.substr(tag.size()));
      std::vector<double> v;
      double x;
      while (in >> x) {
        v.push_back(x);
      }
      return v;
    }
  }
  ADD_FAILURE() << "no data line " << tag;
  return {};
}

// The value of "KEY = value" in the text ("" when absent).
std::string keyValue(const std::string& text, const std::string& key) {
  for (const std::string& l : lines(text)) {
    const std::size_t eq = l.find('=');
    if (eq != std::string::npos) {
      std::string k = l.substr(0, eq);
      k.erase(k.find_last_not_of(' ') + 1);
      if (k == key) {
        return l.substr(l.find_first_not_of(' ', eq + 1));
      }
    }
  }
  return "";
}

// CCSDS 504.0-B-2 annex F2.1: the frame transformation matrix M_BA of a quaternion
// 'from A to B' (X_B = M_BA X_A), written out from the standard, not from Eigen.
Matrix3d standardMba(double q1, double q2, double q3, double qc) {
  Matrix3d M;
  M << q1 * q1 - q2 * q2 - q3 * q3 + qc * qc, 2 * (q1 * q2 + q3 * qc), 2 * (q1 * q3 - q2 * qc),
      2 * (q1 * q2 - q3 * qc), -q1 * q1 + q2 * q2 - q3 * q3 + qc * qc, 2 * (q2 * q3 + q1 * qc),
      2 * (q1 * q3 + q2 * qc), 2 * (q2 * q3 - q1 * qc), -q1 * q1 - q2 * q2 + q3 * q3 + qc * qc;
  return M;
}

std::string replaceLine(const std::string& text, int lineNumber, const std::string& with) {
  std::vector<std::string> ls = lines(text);
  ls.at(static_cast<std::size_t>(lineNumber - 1)) = with;
  std::string out;
  for (const std::string& l : ls) {
    out += l + "\n";
  }
  return out;
}

int lineNumberOf(const std::string& text, const std::string& prefix) {
  const std::vector<std::string> ls = lines(text);
  for (std::size_t i = 0; i < ls.size(); ++i) {
    if (ls[i].rfind(prefix, 0) == 0) {
      return static_cast<int>(i) + 1;
    }
  }
  ADD_FAILURE() << "no line starting with " << prefix;
  return 0;
}

void expectRejected(const std::string& text, bool aem, const std::string& message) {
  try {
    if (aem) {
      cp::parseAem(text, "attitude.aem");
    } else {
      cp::parseOem(text, "trajectory.oem");
    }
    ADD_FAILURE() << "accepted; expected: " << message;
  } catch (const cp::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos)
        << "message: " << e.what() << "\nexpected to contain: " << message;
  }
}

}  // namespace

// Write → read returns the input: times to the microsecond tag resolution, positions and
// velocities to the 16 printed digits, in both frames.
TEST(Ccsds, OemRoundTripReturnsTheSamples) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s);
  for (cp::CcsdsFrame frame : {cp::CcsdsFrame::RswRotating, cp::CcsdsFrame::Local}) {
    const cp::OemEphemeris e = cp::parseOem(cp::oemText(t, s, metadata(frame)));
    ASSERT_EQ(e.t.size(), t.size());
    EXPECT_EQ(e.frame, frame);
    EXPECT_EQ(e.objectName, "TESTSAT");
    EXPECT_EQ(e.centerName, "SERVICER");
    EXPECT_EQ(e.timeSystem, "UTC");
    for (std::size_t k = 0; k < t.size(); ++k) {
      EXPECT_NEAR(e.t[k], t[k], 1e-9);
      EXPECT_LT((e.position[k] - s[k].x).norm(), 1e-14 * (1.0 + s[k].x.norm()));
      EXPECT_LT((e.velocity[k] - s[k].v).norm(), 1e-15 * (1.0 + s[k].v.norm()));
    }
  }
}

TEST(Ccsds, AemRoundTripReturnsTheAttitudesAndRates) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s);
  for (cp::CcsdsFrame frame : {cp::CcsdsFrame::RswRotating, cp::CcsdsFrame::Local}) {
    const cp::AemEphemeris e = cp::parseAem(cp::aemText(t, s, metadata(frame)));
    ASSERT_EQ(e.t.size(), t.size());
    EXPECT_EQ(e.frame, frame);
    for (std::size_t k = 0; k < t.size(); ++k) {
      EXPECT_NEAR(e.t[k], t[k], 1e-9);
      EXPECT_LT(cp::so3::angleBetween(e.attitude[k], s[k].R), 1e-13);
      EXPECT_LT((e.rate[k] - s[k].w).norm(), 1e-15);
    }
  }
}

// Positions are written in km and velocities in km/s: 1 m = 1e-3 km.
TEST(Ccsds, OemWritesKilometres) {
  cp::State s;
  s.x = Vector3d(1.0, 2.0, -3.0);
  s.v = Vector3d(0.5, 0.0, -0.25);
  const std::string text = cp::oemText({0.0}, {s}, metadata(cp::CcsdsFrame::Local));
  const std::vector<double> v = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(v.size(), 6u);
  const double expected[6] = {1e-3, 2e-3, -3e-3, 5e-4, 0.0, -2.5e-4};
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(v[i], expected[i]) << "component " << i;
  }
}

// RSW_ROTATING: (R, S, W) = (z, −x, −y) of the engine frame, on a known vector.
TEST(Ccsds, OemMapsTheEngineFrameOntoRsw) {
  cp::State s;
  s.x = Vector3d(1.0, 2.0, 3.0);
  s.v = Vector3d(4.0, 5.0, 6.0);
  const std::string text = cp::oemText({0.0}, {s}, metadata());
  EXPECT_EQ(keyValue(text, "REF_FRAME"), "RSW_ROTATING");
  const std::vector<double> v = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(v.size(), 6u);
  const double expected[6] = {3e-3, -1e-3, -2e-3, 6e-3, -4e-3, -5e-3};
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(v[i], expected[i]) << "component " << i;
  }
  // The mapping is a proper rotation (R × S = W holds for the mapped axes).
  const Matrix3d F = cp::ccsdsFrameRotation(cp::CcsdsFrame::RswRotating);
  EXPECT_NEAR(F.determinant(), 1.0, 1e-15);
  EXPECT_LT((F * F.transpose() - Matrix3d::Identity()).norm(), 1e-15);
}

// Why (R, S, W) = (z, −x, −y): mapped into RSW, the engine's HCW force is the textbook
// Clohessy–Wiltshire acceleration R̈ = 3n²R + 2nṠ, S̈ = −2nṘ, Ẅ = −n²W (Vallado); the
// reading (R, S, W) = (z, x, y) gets the Coriolis terms wrong.
TEST(Ccsds, RswMappingTurnsTheEngineHcwForceIntoTheClohessyWiltshireEquations) {
  const cp::Environment env = cp::Environment::hcw();
  const double n = env.orbitRate;
  const Vector3d x(0.7, -0.4, 1.3), v(0.02, -0.03, 0.05);
  const Vector3d a = env.force(x, v, 1.0);  // per unit mass
  auto textbook = [n](const Vector3d& r, const Vector3d& rd) {
    return Vector3d(3 * n * n * r[0] + 2 * n * rd[1], -2 * n * rd[0], -n * n * r[2]);
  };
  const Matrix3d F = cp::ccsdsFrameRotation(cp::CcsdsFrame::RswRotating);
  EXPECT_LT((F * a - textbook(F * x, F * v)).norm(), 1e-15);
  Matrix3d naive;  // (R, S, W) = (z, x, y)
  naive << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  EXPECT_GT((naive * a - textbook(naive * x, naive * v)).norm(), 1e-5);
}

// A free drift integrated by the engine, read from the OEM text as numbers (not through
// parseOem), follows the closed-form Clohessy–Wiltshire solution in RSW.
TEST(Ccsds, FreeDriftInTheOemFollowsTheClosedFormClohessyWiltshireSolution) {
  const cp::Environment env = cp::Environment::hcw();
  const double n = env.orbitRate;
  const cp::Integrator integrator(cp::Vehicle{}, env);
  cp::State s;
  s.x = Vector3d(0.5, 0.2, -0.3);
  s.v = Vector3d(0.001, -0.002, 0.0015);
  std::vector<double> t;
  std::vector<cp::State> states;
  for (int k = 0; k <= 10; ++k) {
    t.push_back(60.0 * k);
    states.push_back(s);
    s = integrator.integrate(s, 60.0 * k, 60.0 * (k + 1), 0.5,
                             [](double, const cp::State&) { return cp::Wrench{}; });
  }
  const std::string text = cp::oemText(t, states, metadata());
  const std::vector<double> r0 = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(r0.size(), 6u);
  const double x0 = r0[0], y0 = r0[1], z0 = r0[2], xd = r0[3], yd = r0[4], zd = r0[5];
  const std::vector<double> r = dataLine(text, "2000-01-01T00:10:00.000000");
  ASSERT_EQ(r.size(), 6u);
  const double nt = n * 600.0, c = std::cos(nt), sn = std::sin(nt);
  const double X = (4 - 3 * c) * x0 + sn / n * xd + 2 / n * (1 - c) * yd;
  const double Y = 6 * (sn - nt) * x0 + y0 - 2 / n * (1 - c) * xd + (4 * sn - 3 * nt) / n * yd;
  const double Z = z0 * c + zd / n * sn;
  // km; RK4 with 0.5 s steps is far below a micrometre here.
  EXPECT_NEAR(r[0], X, 1e-12);
  EXPECT_NEAR(r[1], Y, 1e-12);
  EXPECT_NEAR(r[2], Z, 1e-12);
  EXPECT_GT(std::abs(Y - y0), 1e-5);  // the drift is large enough to tell the sign apart
}

// The quaternion 'from A to B' of CCSDS 504.0-B-2 annex F2: its rotation carries the
// frame's axes onto the body axes. Body z turned 90° about engine frame x points along
// engine −y, which is +W in RSW; the written components are those of F·Rx(90°) = Rz(−90°).
TEST(Ccsds, AemQuaternionOfAKnownRotation) {
  cp::State s;
  s.R = cp::so3::exp(Vector3d(kPi / 2, 0.0, 0.0));
  ASSERT_LT((s.R * Vector3d::UnitZ() - Vector3d(0, -1, 0)).norm(), 1e-15);
  const std::string text = cp::aemText({0.0}, {s}, metadata());
  EXPECT_EQ(keyValue(text, "ATTITUDE_DIR"), "A2B");
  EXPECT_EQ(keyValue(text, "REF_FRAME_A"), "RSW_ROTATING");
  EXPECT_EQ(keyValue(text, "REF_FRAME_B"), "SC_BODY_1");
  EXPECT_EQ(keyValue(text, "QUATERNION_TYPE"), "LAST");
  const std::vector<double> v = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(v.size(), 7u);
  const double h = std::sqrt(0.5);
  EXPECT_NEAR(v[0], 0.0, 1e-15);  // Q1
  EXPECT_NEAR(v[1], 0.0, 1e-15);  // Q2
  EXPECT_NEAR(v[2], -h, 1e-15);   // Q3
  EXPECT_NEAR(v[3], h, 1e-15);    // QC
  // Through the standard's own M_BA: body z (X_B = e_z) has RSW coordinates +W.
  const Matrix3d Mba = standardMba(v[0], v[1], v[2], v[3]);
  EXPECT_LT((Mba.transpose() * Vector3d::UnitZ() - Vector3d::UnitZ()).norm(), 1e-15);
  // Body x stays on engine +x, which is −S.
  EXPECT_LT((Mba.transpose() * Vector3d::UnitX() - Vector3d(0, -1, 0)).norm(), 1e-15);
}

// The standard's example (annex F2.2): frame B is frame A turned +90° about Z, so
// Q3 = QC = 0.7071 and X_A = [1, 0, 0] has X_B = [0, −1, 0]. In CUBEPLAN_LOCAL (axes
// unchanged) that is a body turned +90° about z.
TEST(Ccsds, AemReproducesTheStandardsQuaternionExample) {
  cp::State s;
  s.R = cp::so3::exp(Vector3d(0.0, 0.0, kPi / 2));
  const std::string text = cp::aemText({0.0}, {s}, metadata(cp::CcsdsFrame::Local));
  const std::vector<double> v = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(v.size(), 7u);
  EXPECT_NEAR(v[0], 0.0, 1e-15);
  EXPECT_NEAR(v[1], 0.0, 1e-15);
  EXPECT_NEAR(v[2], 0.70710678118654752, 1e-15);
  EXPECT_NEAR(v[3], 0.70710678118654752, 1e-15);
  const Vector3d xb = standardMba(v[0], v[1], v[2], v[3]) * Vector3d::UnitX();
  EXPECT_LT((xb - Vector3d(0, -1, 0)).norm(), 1e-15);
}

// Body rates are written in body axes (RATE_FRAME = REF_FRAME_B) in deg/s, unchanged by
// the frame mapping.
TEST(Ccsds, AemWritesBodyRatesInDegreesPerSecond) {
  cp::State s;
  s.w = Vector3d(0.01, -0.02, kPi / 180.0);
  const std::string text = cp::aemText({0.0}, {s}, metadata());
  EXPECT_EQ(keyValue(text, "ATTITUDE_TYPE"), "QUATERNION/RATE");
  EXPECT_EQ(keyValue(text, "RATE_FRAME"), "REF_FRAME_B");
  const std::vector<double> v = dataLine(text, "2000-01-01T00:00:00.000000");
  ASSERT_EQ(v.size(), 7u);
  EXPECT_NEAR(v[4], 0.01 * 180.0 / kPi, 1e-13);
  EXPECT_NEAR(v[5], -0.02 * 180.0 / kPi, 1e-13);
  EXPECT_NEAR(v[6], 1.0, 1e-14);
}

// Consecutive quaternions stay in one hemisphere (interpolating readers need it) while
// the body turns more than 180°.
TEST(Ccsds, AemQuaternionsKeepOneHemisphere) {
  std::vector<double> t;
  std::vector<cp::State> s;
  for (int k = 0; k <= 36; ++k) {
    cp::State st;
    st.R = cp::so3::exp(Vector3d(0.0, 0.0, 10.0 * k * kPi / 180.0 * 0.999));
    t.push_back(k);
    s.push_back(st);
  }
  const std::string text = cp::aemText(t, s, metadata(cp::CcsdsFrame::Local));
  std::vector<Eigen::Vector4d> q;
  for (const std::string& l : lines(text)) {
    if (l.rfind("2000-", 0) == 0) {
      std::istringstream in(l.substr(l.find(' ')));
      Eigen::Vector4d v;
      in >> v[0] >> v[1] >> v[2] >> v[3];
      q.push_back(v);
    }
  }
  ASSERT_EQ(q.size(), 37u);
  EXPECT_GT(q.front()[3], 0.0);
  for (std::size_t k = 1; k < q.size(); ++k) {
    EXPECT_GT(q[k].dot(q[k - 1]), 0.0) << "sample " << k;
  }
  EXPECT_LT(q.back()[3], 0.0);  // past 180°: QC < 0 rather than a jump
}

TEST(Ccsds, MetadataKeysArePresent) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s, 5);
  const std::string oem = cp::oemText(t, s, metadata());
  EXPECT_EQ(lines(oem).front().rfind("CCSDS_OEM_VERS", 0), 0u);
  EXPECT_EQ(keyValue(oem, "CCSDS_OEM_VERS"), "2.0");
  EXPECT_EQ(keyValue(oem, "CREATION_DATE"), "2025-06-01T12:00:00");
  EXPECT_EQ(keyValue(oem, "ORIGINATOR"), "CUBEPLAN");
  EXPECT_EQ(keyValue(oem, "OBJECT_NAME"), "TESTSAT");
  EXPECT_EQ(keyValue(oem, "OBJECT_ID"), "UNKNOWN");
  EXPECT_EQ(keyValue(oem, "CENTER_NAME"), "SERVICER");
  EXPECT_EQ(keyValue(oem, "REF_FRAME"), "RSW_ROTATING");
  EXPECT_EQ(keyValue(oem, "TIME_SYSTEM"), "UTC");
  EXPECT_EQ(keyValue(oem, "START_TIME"), "2000-01-01T00:00:00.000000");
  EXPECT_EQ(keyValue(oem, "STOP_TIME"), "2000-01-01T00:00:00.400000");
  EXPECT_GT(lineNumberOf(oem, "META_STOP"), lineNumberOf(oem, "META_START"));
  const std::string aem = cp::aemText(t, s, metadata());
  EXPECT_EQ(lines(aem).front().rfind("CCSDS_AEM_VERS", 0), 0u);
  EXPECT_EQ(keyValue(aem, "CCSDS_AEM_VERS"), "1.0");
  for (const char* key : {"CREATION_DATE", "ORIGINATOR", "OBJECT_NAME", "OBJECT_ID", "CENTER_NAME",
                          "TIME_SYSTEM", "START_TIME", "STOP_TIME"}) {
    EXPECT_EQ(keyValue(aem, key), keyValue(oem, key)) << key;
  }
  EXPECT_LT(lineNumberOf(aem, "META_STOP"), lineNumberOf(aem, "DATA_START"));
  EXPECT_LT(lineNumberOf(aem, "DATA_START"), lineNumberOf(aem, "DATA_STOP"));
}

// The epoch of t = 0 comes from the metadata; tags carry over days, months and the leap
// day; the default is 2000-01-01T00:00:00 UTC.
TEST(Ccsds, TimeTagsAreTheEpochPlusT) {
  cp::CcsdsMetadata m = metadata();
  EXPECT_STREQ(cp::kDefaultCcsdsEpoch, m.epoch.c_str());
  m.epoch = "2024-02-28T23:59:59.5";
  const std::vector<double> t = {0.0, 0.5, 86400.25};
  const std::string text = cp::oemText(t, std::vector<cp::State>(3), m);
  EXPECT_EQ(keyValue(text, "START_TIME"), "2024-02-28T23:59:59.500000");
  EXPECT_EQ(dataLine(text, "2024-02-29T00:00:00.000000").size(), 6u);
  EXPECT_EQ(keyValue(text, "STOP_TIME"), "2024-02-29T23:59:59.750000");
  m.epoch = "2023-365T23:59:59";  // day-of-year form
  const std::string doy = cp::oemText({0.0, 1.0}, std::vector<cp::State>(2), m);
  EXPECT_EQ(keyValue(doy, "STOP_TIME"), "2024-01-01T00:00:00.000000");
  EXPECT_DOUBLE_EQ(cp::ccsdsSecondsBetween("2023-12-31T23:00:00", "2024-001T01:00:00.5Z"), 7200.5);
}

TEST(Ccsds, WriterRejectsBadInput) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s, 3);
  auto rejects = [&](const std::vector<double>& tt, const std::vector<cp::State>& ss,
                     const cp::CcsdsMetadata& m, const std::string& field) {
    try {
      cp::oemText(tt, ss, m);
      ADD_FAILURE() << "accepted; expected an error naming " << field;
    } catch (const cp::InvalidInput& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  rejects({0.0, 0.2, 0.1}, s, metadata(), "t[2]");
  rejects({0.0, 0.0000001, 0.2}, s, metadata(), "t[1]");  // same microsecond tag
  rejects({0.0, 0.1}, s, metadata(), "states");
  rejects({}, {}, metadata(), "t");
  cp::CcsdsMetadata m = metadata();
  m.epoch = "2000-02-30T00:00:00";
  rejects(t, s, m, "ccsds.epoch");
  m = metadata();
  m.creationDate.clear();
  rejects(t, s, m, "ccsds.creationDate");
  m = metadata();
  m.objectName = "SAT\nTWO";
  rejects(t, s, m, "ccsds.objectName");
  std::vector<cp::State> bad = s;
  bad[1].R(0, 0) = 2.0;
  rejects(t, bad, metadata(), "states[1].R");
  bad = s;
  bad[2].v.x() = std::nan("");
  rejects(t, bad, metadata(), "states[2]");
}

// Malformed text is rejected with the line that is wrong.
TEST(Ccsds, OemReaderNamesTheBadLine) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s, 4);
  const std::string good = cp::oemText(t, s, metadata());
  const int first = lineNumberOf(good, "2000-01-01T00:00:00.000000");
  const int second = first + 1;
  expectRejected(replaceLine(good, first, "2000-01-01T00:00:00.000000 1 2 3 4 5 abc"), false,
                 "trajectory.oem: line " + std::to_string(first) + ": field 7 'abc'");
  expectRejected(replaceLine(good, second, "2000-01-01T00:00:00.100000 1 2 3"), false,
                 "line " + std::to_string(second) + ": expected an ephemeris line");
  expectRejected(replaceLine(good, second, "2000-13-01T00:00:00 1 2 3 4 5 6"), false,
                 "line " + std::to_string(second) + ": '2000-13-01T00:00:00' is not");
  expectRejected(replaceLine(good, second, "2000-01-01T00:00:00.000000 1 2 3 4 5 6"), false,
                 "line " + std::to_string(second) + ": time tags must increase");
  expectRejected(replaceLine(good, second, "2000-01-02T00:00:00.000000 1 2 3 4 5 6"), false,
                 "line " + std::to_string(second) + ": time tag outside START_TIME");
  const int frame = lineNumberOf(good, "REF_FRAME");
  expectRejected(replaceLine(good, frame, "REF_FRAME = EME2000"), false,
                 "line " + std::to_string(frame) + ": REF_FRAME 'EME2000' cannot be converted");
  expectRejected(replaceLine(good, frame, "REF_FRAMES = RSW_ROTATING"), false,
                 "line " + std::to_string(frame) + ": 'REF_FRAMES' is not a keyword");
  const int stop = lineNumberOf(good, "META_STOP");
  expectRejected(
      replaceLine(good, stop, "COMMENT no stop"), false,
      "line " + std::to_string(first) + ": expected KEYWORD = value or META_STOP in the metadata");
  expectRejected(replaceLine(good, 1, "CCSDS_OEM_VERS = 4.0"), false,
                 "line 1: CCSDS_OEM_VERS 4.0 is not supported");
  expectRejected(replaceLine(good, 1, "CCSDS_AEM_VERS = 1.0"), false,
                 "line 1: expected CCSDS_OEM_VERS");
  const int center = lineNumberOf(good, "CENTER_NAME");
  expectRejected(replaceLine(good, center, "COMMENT"), false, "the metadata has no CENTER_NAME");
  expectRejected(good + "META_START\n", false, "a second segment (META_START) is not supported");
  expectRejected("", false, "trajectory.oem: is empty");
}

TEST(Ccsds, AemReaderNamesTheBadLine) {
  std::vector<double> t;
  std::vector<cp::State> s;
  samples(t, s, 4);
  const std::string good = cp::aemText(t, s, metadata());
  const int first = lineNumberOf(good, "2000-01-01T00:00:00.000000");
  expectRejected(replaceLine(good, first, "2000-01-01T00:00:00.000000 0 0 0 1"), true,
                 "attitude.aem: line " + std::to_string(first) + ": expected 8 fields");
  expectRejected(replaceLine(good, first, "2000-01-01T00:00:00.000000 0 0 0 0 0 0 0"), true,
                 "line " + std::to_string(first) + ": the quaternion is not a unit quaternion");
  const int qtype = lineNumberOf(good, "QUATERNION_TYPE");
  expectRejected(replaceLine(good, qtype, "QUATERNION_TYPE = MIDDLE"), true,
                 "line " + std::to_string(qtype) + ": QUATERNION_TYPE must be FIRST or LAST");
  const int dir = lineNumberOf(good, "ATTITUDE_DIR");
  expectRejected(replaceLine(good, dir, "ATTITUDE_DIR = B2B"), true,
                 "line " + std::to_string(dir) + ": ATTITUDE_DIR must be A2B or B2A");
  const int b = lineNumberOf(good, "REF_FRAME_B");
  expectRejected(replaceLine(good, b, "REF_FRAME_B = ICRF"), true,
                 "line " + std::to_string(b) + ": neither REF_FRAME_A nor REF_FRAME_B");
  const int stop = lineNumberOf(good, "DATA_STOP");
  expectRejected(replaceLine(good, stop, "COMMENT"), true, "attitude.aem: has no DATA_STOP");
  expectRejected(good + "1\n", true,
                 "line " + std::to_string(static_cast<int>(lines(good).size()) + 1) +
                     ": text after DATA_STOP");
  expectRejected(replaceLine(good, 1, "CCSDS_AEM_VERS = 2.0"), true,
                 "line 1: CCSDS_AEM_VERS 2.0 is not supported");
}

// The reader follows QUATERNION_TYPE, ATTITUDE_DIR and which frame is the body, as other
// writers set them: the same body attitude (+90° about z) written four ways.
TEST(Ccsds, AemReaderFollowsTheStatedConventions) {
  const Matrix3d expected = cp::so3::exp(Vector3d(0.0, 0.0, kPi / 2));
  const double h = std::sqrt(0.5);
  struct Case {
    const char* a;
    const char* b;
    const char* dir;
    const char* type;
    double q[4];  // as written
  };
  // Frame → body rotation: +90° about z; body → frame: −90°.
  const Case cases[] = {
      {"CUBEPLAN_LOCAL", "SC_BODY_1", "A2B", "LAST", {0, 0, h, h}},
      {"CUBEPLAN_LOCAL", "SC_BODY_1", "A2B", "FIRST", {h, 0, 0, h}},
      {"SC_BODY_1", "CUBEPLAN_LOCAL", "B2A", "FIRST", {h, 0, 0, h}},
      {"SC_BODY_1", "CUBEPLAN_LOCAL", "A2B", "LAST", {0, 0, -h, h}},
      {"CUBEPLAN_LOCAL", "SC_BODY_1", "B2A", "LAST", {0, 0, -h, h}},
  };
  for (const Case& c : cases) {
    char line[200];
    std::snprintf(line, sizeof line, "2001-001T00:00:00 %.17g %.17g %.17g %.17g\n", c.q[0], c.q[1],
                  c.q[2], c.q[3]);
    const std::string text = std::string(
                                 "CCSDS_AEM_VERS = 1.0\nCREATION_DATE = 2001-001T00:00:00\n"
                                 "ORIGINATOR = TEST\nMETA_START\nOBJECT_NAME = X\n"
                                 "OBJECT_ID = UNKNOWN\nREF_FRAME_A = ") +
                             c.a + "\nREF_FRAME_B = " + c.b + "\nATTITUDE_DIR = " + c.dir +
                             "\nTIME_SYSTEM = UTC\nSTART_TIME = 2001-001T00:00:00\n"
                             "STOP_TIME = 2001-001T00:00:00\nATTITUDE_TYPE = QUATERNION\n"
                             "QUATERNION_TYPE = " +
                             c.type + "\nMETA_STOP\nDATA_START\n" + line + "DATA_STOP\n";
    const cp::AemEphemeris e = cp::parseAem(text);
    ASSERT_EQ(e.attitude.size(), 1u);
    EXPECT_LT(cp::so3::angleBetween(e.attitude[0], expected), 1e-15)
        << c.a << " " << c.b << " " << c.dir << " " << c.type;
  }
}
