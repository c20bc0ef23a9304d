// Contact detection between the vehicle's box and the six wall boxes of the tank, by Bullet's
// collision world (box-box detector, persistent manifolds). Bullet only detects; the contact
// force is the engine's spring-damper law (dynamics.hpp), integrated with the rest of the ODE.
#pragma once

#include <memory>

#include "dynamics.hpp"

class btCollisionWorld;

namespace auvtune::engine {

class TankContacts {
 public:
  TankContacts(const TankConfig& tank, const VehicleConfig& vehicle);
  ~TankContacts();
  TankContacts(const TankContacts&) = delete;
  TankContacts& operator=(const TankContacts&) = delete;

  // Fills `out` with the manifold points of the vehicle against the walls for the step of
  // length dt_s that starts at state x. Returns the deepest penetration at x (0 if none).
  double detect(const RigidBodyState& x, ContactSet& out, double dt_s);

  // How many detections reached Bullet (the rest ended in the interior test).
  long bullet_queries() const { return bullet_queries_; }

 private:
  struct BulletWorld;
  std::unique_ptr<BulletWorld> bt_;
  Vec3 inner_lo_N_m_, inner_hi_N_m_;  // the tank's inner volume, shrunk by the margin
  Vec3 half_size_B_m_;
  double bound_radius_m_ = 0.0;  // radius of the sphere around the box
  long bullet_queries_ = 0;
};

}  // namespace auvtune::engine
