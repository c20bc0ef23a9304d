#include "controller.hpp"

#include "adaptive_controller.hpp"
#include "pid_controller.hpp"

namespace auvtune::engine {

Vec3 saturate(const Vec3& tau, double limit) { return tau.cwiseMax(-limit).cwiseMin(limit); }

std::unique_ptr<AttitudeController> make_controller(ControllerKind kind,
                                                    const ControllersConfig& cfg) {
  if (kind == ControllerKind::kPid)
    return std::make_unique<IntrinsicPid>(cfg.pid, cfg.torque_limit_Nm);
  return std::make_unique<VehicleFixedAdaptive>(cfg.adaptive, cfg.torque_limit_Nm);
}

}  // namespace auvtune::engine
