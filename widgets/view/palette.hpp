#pragma once

#include <QColor>

namespace cubeplan::widgets {

/// The colours of the 3-D scene view. Lit surfaces are shaded (their pixels are these
/// colours scaled by the light they receive); lines and overlays use them unshaded.
struct ScenePalette {
  static constexpr QColor backgroundTop{68, 74, 84};
  static constexpr QColor backgroundBottom{28, 31, 36};
  static constexpr QColor gridMinor{112, 120, 132};
  static constexpr QColor gridMajor{150, 158, 170};
  static constexpr QColor axisX{232, 84, 72};   ///< frame / body x
  static constexpr QColor axisY{108, 196, 78};  ///< frame / body y
  static constexpr QColor axisZ{74, 144, 232};  ///< frame / body z
  static constexpr QColor obstacle{106, 147, 200};
  static constexpr QColor vehicle{230, 180, 34};
  static constexpr QColor vehicleEdge{90, 66, 12};
  static constexpr QColor nozzle{60, 62, 66};
  static constexpr QColor plume{255, 150, 60};
  static constexpr QColor start{63, 207, 142};
  static constexpr QColor goal{167, 123, 255};
  static constexpr QColor path{255, 61, 154};              ///< the planned path
  static constexpr QColor failedPath{255, 170, 40};        ///< a path that is no feasible plan
  static constexpr QColor collidingPath{255, 40, 40};      ///< where it comes too close
  static constexpr QColor stalePath{150, 150, 150};        ///< a plan for an earlier scene
  static constexpr QColor sample{176, 188, 204};           ///< a feasible CE sample
  static constexpr QColor infeasibleSample{208, 96, 96};   ///< an infeasible CE sample
  static constexpr QColor elite{180, 240, 60};             ///< the elite samples
  static constexpr QColor best{56, 225, 255};              ///< the best sample so far
  static constexpr QColor fieldOfView{120, 200, 255};      ///< sensor cone
  static constexpr QColor sunKeepOut{255, 216, 74};        ///< sun keep-out cone
  static constexpr QColor selection{255, 123, 28};         ///< selected start / goal ghost
  static constexpr QColor selectedObstacle{218, 129, 71};  ///< obstacle tinted by selection
  static constexpr QColor handleActive{255, 230, 80};      ///< hovered / dragged handle
  static constexpr QColor linkVehicle{40, 214, 196};       ///< the vehicle flown over the link
  static constexpr QColor linkGhost{236, 240, 246};        ///< the plan at the link's stream time
  static constexpr QColor down{250, 250, 255};             ///< the local "down" arrow
  static constexpr QColor text{228, 232, 238};
  static constexpr QColor warning{255, 110, 96};

  /// Opacities of the translucent items.
  static constexpr double sampleAlpha = 0.22;
  static constexpr double infeasibleAlpha = 0.10;
  static constexpr double eliteAlpha = 0.9;
  static constexpr double ghostAlpha = 0.28;
  static constexpr double coneAlpha = 0.16;
};

}  // namespace cubeplan::widgets
