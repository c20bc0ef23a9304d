#include "controller.hpp"

#include "adaptive_controller.hpp"
#include "pid_controller.hpp"

namespace auvtune::engine {

std::unique_ptr<AttitudeController> make_controller(ControllerKind kind,
                                                    const ControllersConfig& cfg) {
  if (kind == ControllerKind::kPid)
    return std::make_unique<IntrinsicPid>(cfg.pid, cfg.torque_limit_Nm);
  return std::make_unique<VehicleFixedAdaptive>(cfg.adaptive, cfg.torque_limit_Nm);
}

}  // namespace auvtune::engine
