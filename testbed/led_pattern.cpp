#include "testbed/led_pattern.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace cubeplan::testbed {

namespace {

using json = nlohmann::json;

std::string typeName(const json& v) {
  if (v.is_number())
    return "a number";
  if (v.is_string())
    return "string " + v.dump();
  if (v.is_array())
    return "an array";
  if (v.is_object())
    return "an object";
  if (v.is_boolean())
    return v.dump();
  return "null";
}

std::string index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

double diameter(const std::vector<Eigen::Vector3d>& p) {
  double d = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      d = std::max(d, (p[i] - p[j]).norm());
  return d;
}

// The rotation R and translation t minimising Σ‖R a_i + t − b_i‖² (Kabsch, proper
// rotation), over the columns of a and b.
void align(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, Eigen::Matrix3d& R,
           Eigen::Vector3d& t) {
  const Eigen::Vector3d ca = a.rowwise().mean();
  const Eigen::Vector3d cb = b.rowwise().mean();
  const Eigen::Matrix3d H = (a.colwise() - ca) * (b.colwise() - cb).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  R = svd.matrixV() * D * svd.matrixU().transpose();
  t = cb - R * ca;
}

}  // namespace

double congruenceDistance(const LedVehicle& a, const LedVehicle& b) {
  const bool self = &a == &b;
  const std::size_t n = a.leds.size();
  if (n != b.leds.size() || n < 3)
    return std::numeric_limits<double>::infinity();
  // The base triple of `a`: the one of largest area (best conditioned).
  std::size_t i0 = 0, i1 = 1, i2 = 2;
  double bestArea = -1.0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const double area = (a.leds[j] - a.leds[i]).cross(a.leds[k] - a.leds[i]).norm();
        if (area > bestArea) {
          bestArea = area;
          i0 = i, i1 = j, i2 = k;
        }
      }
  const double slack = 0.25 * std::max(diameter(a.leds), diameter(b.leds));
  const double d01 = (a.leds[i0] - a.leds[i1]).norm();
  const double d02 = (a.leds[i0] - a.leds[i2]).norm();
  const double d12 = (a.leds[i1] - a.leds[i2]).norm();
  Eigen::Matrix3Xd A(3, n), B(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    A.col(static_cast<Eigen::Index>(i)) = a.leds[i];
    B.col(static_cast<Eigen::Index>(i)) = b.leds[i];
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j0 = 0; j0 < n; ++j0)
    for (std::size_t j1 = 0; j1 < n; ++j1) {
      if (j1 == j0 || std::abs((b.leds[j0] - b.leds[j1]).norm() - d01) > slack)
        continue;
      for (std::size_t j2 = 0; j2 < n; ++j2) {
        if (j2 == j0 || j2 == j1 || std::abs((b.leds[j0] - b.leds[j2]).norm() - d02) > slack ||
            std::abs((b.leds[j1] - b.leds[j2]).norm() - d12) > slack)
          continue;
        Eigen::Matrix3Xd a3(3, 3), b3(3, 3);
        a3 << a.leds[i0], a.leds[i1], a.leds[i2];
        b3 << b.leds[j0], b.leds[j1], b.leds[j2];
        Eigen::Matrix3d R;
        Eigen::Vector3d t;
        align(a3, b3, R, t);
        // Each LED of `a`, moved, to its nearest LED of `b`: a permutation or nothing.
        std::vector<std::size_t> perm(n);
        std::vector<bool> used(n, false);
        bool bijective = true;
        bool identity = true;
        for (std::size_t i = 0; i < n && bijective; ++i) {
          const Eigen::Vector3d p = R * a.leds[i] + t;
          std::size_t nearest = 0;
          double dn = std::numeric_limits<double>::infinity();
          for (std::size_t j = 0; j < n; ++j) {
            const double d = (b.leds[j] - p).norm();
            if (d < dn)
              dn = d, nearest = j;
          }
          bijective = !used[nearest];
          used[nearest] = true;
          perm[i] = nearest;
          identity = identity && nearest == i;
        }
        if (!bijective || (self && identity))
          continue;
        Eigen::Matrix3Xd Bp(3, n);
        for (std::size_t i = 0; i < n; ++i)
          Bp.col(static_cast<Eigen::Index>(i)) = B.col(static_cast<Eigen::Index>(perm[i]));
        align(A, Bp, R, t);
        const double worst = ((R * A).colwise() + t - Bp).colwise().norm().maxCoeff();
        best = std::min(best, worst);
      }
    }
  return best;
}

void checkLedVehicle(const LedVehicle& v, const std::string& source, const std::string& field) {
  const std::string who = "vehicle '" + v.name + "'";
  if (v.leds.size() < 4)
    throw LedPatternError(source, field,
                          who + " has " + std::to_string(v.leds.size()) +
                              " LEDs; the pose needs at least 4 (non-coplanar)");
  const double size = diameter(v.leds);
  for (std::size_t i = 0; i < v.leds.size(); ++i)
    for (std::size_t j = i + 1; j < v.leds.size(); ++j)
      if ((v.leds[i] - v.leds[j]).norm() < 0.005)
        throw LedPatternError(source, field,
                              who + ": LEDs " + std::to_string(i) + " and " + std::to_string(j) +
                                  " are less than 5 mm apart");
  Eigen::Matrix3Xd P(3, v.leds.size());
  for (std::size_t i = 0; i < v.leds.size(); ++i)
    P.col(static_cast<Eigen::Index>(i)) = v.leds[i];
  const Eigen::Vector3d c = P.rowwise().mean();
  const Eigen::Matrix3Xd Q = P.colwise() - c;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(Q, Eigen::ComputeFullU);
  const Eigen::Vector3d normal = svd.matrixU().col(2);
  const double offPlane = (normal.transpose() * Q).cwiseAbs().maxCoeff();
  if (offPlane < kLedPatternTolerance * size) {
    std::ostringstream s;
    s << who << ": the LEDs are coplanar (all within " << offPlane * 1000.0
      << " mm of one plane); the pose needs LEDs off the plane";
    throw LedPatternError(source, field, s.str());
  }
  const double sym = congruenceDistance(v, v);
  if (sym < kLedPatternTolerance * size) {
    std::ostringstream s;
    s << who << ": the pattern is symmetric (a rotation maps it onto itself with LEDs "
      << "exchanged, every LED within " << sym * 1000.0
      << " mm), so its pose would be ambiguous; move an LED";
    throw LedPatternError(source, field, s.str());
  }
}

std::vector<LedVehicle> parseLedPatterns(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t offset = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    int line = 1;
    std::size_t lineStart = 0;
    for (std::size_t i = 0; i < offset; ++i)
      if (text[i] == '\n')
        ++line, lineStart = i + 1;
    std::string detail = e.what();
    if (const auto colon = detail.rfind(": "); colon != std::string::npos)
      detail = detail.substr(colon + 2);
    if (text.find_first_not_of(" \t\r\n") == std::string::npos)
      detail = "the file is empty";
    throw LedPatternError(
        source + ":" + std::to_string(line) + ":" + std::to_string(offset - lineStart + 1), "",
        "invalid JSON: " + detail);
  } catch (const json::exception& e) {
    // The parser's other refusal: a number outside double's range (out_of_range 406),
    // which carries no position (found by fuzz_leds: tests/data/fuzz/leds-number-overflow.json).
    std::string detail = e.what();
    if (const auto bracket = detail.find("] "); bracket != std::string::npos)
      detail = detail.substr(bracket + 2);
    throw LedPatternError(source, "", "invalid JSON: " + detail);
  }
  if (!doc.is_object())
    throw LedPatternError(source, "(top level)", "expected an object, found " + typeName(doc));
  for (const auto& [key, value] : doc.items())
    if (key != "cubeplan_leds" && key != "vehicles")
      throw LedPatternError(source, key, "unknown field (expected cubeplan_leds, vehicles)");
  if (!doc.contains("cubeplan_leds"))
    throw LedPatternError(source, "cubeplan_leds",
                          "required field is missing (the format version, 1)");
  const json& version = doc["cubeplan_leds"];
  if (!version.is_number_integer() || version.get<long long>() != 1)
    throw LedPatternError(source, "cubeplan_leds",
                          "unsupported version " + version.dump() + " (this reader reads 1)");
  if (!doc.contains("vehicles"))
    throw LedPatternError(source, "vehicles", "required field is missing");
  const json& vehicles = doc["vehicles"];
  if (!vehicles.is_array() || vehicles.empty())
    throw LedPatternError(
        source, "vehicles",
        "expected a non-empty array of vehicles, found " +
            (vehicles.is_array() ? std::string("an empty array") : typeName(vehicles)));
  std::vector<LedVehicle> out;
  for (std::size_t vi = 0; vi < vehicles.size(); ++vi) {
    const std::string vpath = index("vehicles", vi);
    const json& jv = vehicles[vi];
    if (!jv.is_object())
      throw LedPatternError(source, vpath, "expected an object, found " + typeName(jv));
    for (const auto& [key, value] : jv.items())
      if (key != "name" && key != "leds")
        throw LedPatternError(source, vpath + "." + key, "unknown field (expected name, leds)");
    LedVehicle v;
    if (!jv.contains("name"))
      throw LedPatternError(source, vpath + ".name", "required field is missing");
    if (!jv["name"].is_string() || jv["name"].get<std::string>().empty())
      throw LedPatternError(source, vpath + ".name",
                            "expected a non-empty string, found " + typeName(jv["name"]));
    v.name = jv["name"].get<std::string>();
    for (const LedVehicle& other : out)
      if (other.name == v.name)
        throw LedPatternError(source, vpath + ".name", "vehicle '" + v.name + "' is named twice");
    if (!jv.contains("leds"))
      throw LedPatternError(source, vpath + ".leds", "required field is missing");
    const json& leds = jv["leds"];
    if (!leds.is_array())
      throw LedPatternError(source, vpath + ".leds",
                            "expected an array of [x, y, z] (m), found " + typeName(leds));
    for (std::size_t li = 0; li < leds.size(); ++li) {
      const std::string lpath = index(vpath + ".leds", li);
      const json& jl = leds[li];
      if (!jl.is_array() || jl.size() != 3)
        throw LedPatternError(source, lpath, "expected [x, y, z] (m), found " + jl.dump());
      Eigen::Vector3d p;
      for (std::size_t k = 0; k < 3; ++k) {
        if (!jl[k].is_number() || !std::isfinite(jl[k].get<double>()))
          throw LedPatternError(source, index(lpath, k),
                                "expected a finite number, found " + typeName(jl[k]));
        p[static_cast<Eigen::Index>(k)] = jl[k].get<double>();
      }
      v.leds.push_back(p);
    }
    checkLedVehicle(v, source, vpath + ".leds");
    for (const LedVehicle& other : out) {
      const double d = congruenceDistance(v, other);
      if (d < kLedPatternTolerance * std::max(diameter(v.leds), diameter(other.leds))) {
        std::ostringstream s;
        s << "vehicle '" << v.name << "' has the same pattern as vehicle '" << other.name
          << "' (congruent within " << d * 1000.0 << " mm): they could not be told apart";
        throw LedPatternError(source, vpath + ".leds", s.str());
      }
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<LedVehicle> loadLedPatterns(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw LedPatternError(path, "", "cannot open the LED pattern file");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad())
    throw LedPatternError(path, "", "cannot read the LED pattern file");
  return parseLedPatterns(s.str(), path);
}

std::string ledPatternsToJson(const std::vector<LedVehicle>& vehicles) {
  std::ostringstream s;
  s.precision(17);
  s << "{\"cubeplan_leds\": 1, \"vehicles\": [\n";
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    s << "  {\"name\": " << json(vehicles[i].name).dump() << ", \"leds\": [";
    for (std::size_t j = 0; j < vehicles[i].leds.size(); ++j) {
      const Eigen::Vector3d& p = vehicles[i].leds[j];
      s << (j ? ", " : "") << "[" << p.x() << ", " << p.y() << ", " << p.z() << "]";
    }
    s << "]}" << (i + 1 < vehicles.size() ? "," : "") << "\n";
  }
  s << "]}\n";
  return s.str();
}

}  // namespace cubeplan::testbed
