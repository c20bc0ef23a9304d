// The default vehicle with every dissipative term off (Table 3's damping and the drag): the
// torque-free and force-free motion that the dynamics and plant tests check closed forms on.
#pragma once

#include "config.hpp"

namespace auvtune::engine {

inline VehicleConfig LosslessVehicle() {
  VehicleConfig v;
  v.damping_quadratic_Nms2.setZero();
  v.damping_linear_Nms.setZero();
  v.drag_linear_Nspm.setZero();
  v.drag_quadratic_Ns2pm2.setZero();
  return v;
}

}  // namespace auvtune::engine
