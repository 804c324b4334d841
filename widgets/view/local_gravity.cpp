#include "widgets/view/local_gravity.hpp"

#include <Eigen/Geometry>
#include <QPromise>
#include <QThreadPool>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <utility>

#include "scene/problem.hpp"

namespace cubeplan::widgets {

std::optional<Eigen::Vector3d> restAcceleration(const planner::Environment& env,
                                                const Eigen::Vector3d& x) {
  Eigen::Vector3d a;
  switch (env.model) {
    case planner::Environment::Model::Gravity:
      a = env.gravity;
      break;
    case planner::Environment::Model::Polyhedron: {
      if (!env.polyhedron || !x.allFinite()) {
        return std::nullopt;
      }
      const Eigen::Vector3d& w = env.spin;
      a = env.polyhedron->acceleration(x) - w.cross(w.cross(x - env.polyhedron->centerOfMass()));
      break;
    }
    case planner::Environment::Model::Hcw:
    case planner::Environment::Model::None:
      return std::nullopt;
  }
  if (!a.allFinite() || a.squaredNorm() == 0.0) {
    return std::nullopt;
  }
  return a;
}

namespace {

// Doubles exactly (hex), so that any change of an input changes the key.
void append(std::string& key, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%a;", v);
  key += buf;
}

void append(std::string& key, const std::string& s) {
  key += std::to_string(s.size());
  key += ':';
  key += s;
  key += ';';
}

GravityFieldResult build(const scene::Scenario& s, std::string key) {
  GravityFieldResult r;
  r.key = std::move(key);
  try {
    r.field = scene::makePolyhedronGravity(s);
  } catch (const scene::ScenarioError& e) {
    r.fieldName = e.field();
    r.problem = e.problem();
  } catch (const std::exception& e) {
    r.fieldName = "environment";
    r.problem = e.what();
  }
  return r;
}

}  // namespace

std::string GravityFieldBuilder::inputKey(const scene::Scenario& s) {
  const planner::Environment& e = s.environment;
  if (e.model != planner::Environment::Model::Polyhedron) {
    return {};
  }
  std::string key = "polyhedron;";
  append(key, e.body);
  append(key, e.density);
  append(key, e.gm);
  const auto it = std::find_if(s.obstacles.begin(), s.obstacles.end(),
                               [&](const scene::ObstacleSpec& o) { return o.name == e.body; });
  if (it == s.obstacles.end()) {
    // The message lists the mesh obstacles there are.
    key += "missing;";
    for (const scene::ObstacleSpec& o : s.obstacles) {
      append(key, o.name);
      key += scene::toString(o.shape);
      key += ';';
    }
    return key;
  }
  key += scene::toString(it->shape);
  key += ';';
  append(key, it->meshResolved.empty() ? it->mesh : it->meshResolved);
  append(key, it->scale);
  for (int k = 0; k < 3; ++k) {
    append(key, it->position[k]);
  }
  for (int k = 0; k < 4; ++k) {
    append(key, it->orientation.coeffs()[k]);
  }
  return key;
}

GravityFieldBuilder::GravityFieldBuilder(QObject* parent) : QObject(parent) {
  connect(&watcher_, &QFutureWatcherBase::finished, this, &GravityFieldBuilder::arrived);
}

// A build still running finishes on its worker and its result is dropped with the promise.
GravityFieldBuilder::~GravityFieldBuilder() = default;

void GravityFieldBuilder::request(const scene::Scenario& scenario) {
  std::string key = inputKey(scenario);
  if (key == key_) {
    return;
  }
  key_ = key;
  result_ = GravityFieldResult{};
  if (key_.empty()) {
    busy_ = false;
    emit finished();
    return;
  }
  busy_ = true;
  auto promise = std::make_shared<QPromise<GravityFieldResult>>();
  watcher_.setFuture(promise->future());
  promise->start();
  QThreadPool::globalInstance()->start([promise, s = scenario, key = std::move(key)]() mutable {
    promise->addResult(build(s, std::move(key)));
    promise->finish();
  });
}

void GravityFieldBuilder::arrived() {
  const QFuture<GravityFieldResult> f = watcher_.future();
  if (f.resultCount() == 0) {
    return;
  }
  GravityFieldResult r = f.result();
  if (r.key != key_) {
    return;  // overtaken by a later request
  }
  result_ = std::move(r);
  busy_ = false;
  emit finished();
}

}  // namespace cubeplan::widgets
