#pragma once

#include <Eigen/Core>
#include <QFutureWatcher>
#include <QObject>
#include <QString>
#include <memory>
#include <optional>
#include <string>

#include "planner/environment.hpp"
#include "planner/polyhedron_gravity.hpp"
#include "scene/scenario.hpp"

namespace cubeplan::widgets {

/// The acceleration a body at rest at `x` (frame axes) feels from the environment, m/s²:
/// the constant gravity g (model Gravity), or for the polyhedron the exact Werner–Scheeres
/// field of env.polyhedron plus the centrifugal term of the body's spin,
/// a(x) − Ω × (Ω × (x − c)) (c its centre of mass; the Coriolis term vanishes at rest).
/// Its direction is the local "down" a plumb line would show in the frame. nullopt for
/// HCW and None (no gravity field to speak of), for the polyhedron without its field,
/// and where the acceleration is zero or not finite.
std::optional<Eigen::Vector3d> restAcceleration(const planner::Environment& env,
                                                const Eigen::Vector3d& x);

/// What a polyhedron field build gave: the field, or why there is none.
struct GravityFieldResult {
  std::string key;                                          ///< GravityFieldBuilder::inputKey
  std::shared_ptr<const planner::PolyhedronGravity> field;  ///< null on failure
  std::string fieldName;  ///< the scenario field at fault, e.g. "environment.body"
  std::string problem;    ///< what is wrong with it (empty on success)
};

/// Builds the polyhedron gravity field of a scenario (scene::makePolyhedronGravity: the
/// mesh obstacle environment.body at its pose and scale) on a worker thread, so that a
/// large shape model never stalls the GUI. request() starts a build when the inputs of
/// the field (the environment's body, density and G M, and that obstacle's shape, mesh,
/// scale and pose) differ from those of the last request, and drops the field for any
/// other model; finished() says that field() / problem() describe the latest request
/// (the result of a request overtaken by another is dropped). Building the field itself
/// is cheap (the lattice of the cached field is filled during planning); importing the
/// mesh is what may take a while, once per file (scene::MeshRepository).
class GravityFieldBuilder : public QObject {
  Q_OBJECT

 public:
  explicit GravityFieldBuilder(QObject* parent = nullptr);
  ~GravityFieldBuilder() override;

  void request(const scene::Scenario& scenario);
  /// True while the build for the latest request runs.
  bool busy() const { return busy_; }
  /// The field of the latest request (null while busy, on failure, or for another model).
  const std::shared_ptr<const planner::PolyhedronGravity>& field() const { return result_.field; }
  /// The scenario field at fault and the problem when the build failed, else empty.
  const std::string& problemField() const { return result_.fieldName; }
  const std::string& problem() const { return result_.problem; }
  /// The key of the inputs of a polyhedron field (empty for another model).
  static std::string inputKey(const scene::Scenario& scenario);

 signals:
  /// The build for the latest request is done (or the request needed no build).
  void finished();

 private:
  void arrived();

  std::string key_;
  bool busy_ = false;
  GravityFieldResult result_;
  QFutureWatcher<GravityFieldResult> watcher_;
};

}  // namespace cubeplan::widgets
