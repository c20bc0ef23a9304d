#include "tank_contacts.hpp"

#include <btBulletCollisionCommon.h>

#include <vector>

namespace auvtune::engine {
namespace {
btVector3 to_bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 to_eigen(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }

// One vehicle against six walls needs a handful of manifolds and algorithms; Bullet's default
// pools (4096 of each) cost more to allocate and clear than a whole 50 s run's detection.
btDefaultCollisionConstructionInfo small_pools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 64;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
  return info;
}
}  // namespace

struct TankContacts::BulletWorld {
  btDefaultCollisionConfiguration config{small_pools()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btBoxShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> walls;
  std::unique_ptr<btCollisionObject> vehicle;

  ~BulletWorld() {
    for (auto& w : walls) world.removeCollisionObject(w.get());
    if (vehicle) world.removeCollisionObject(vehicle.get());
  }
};

TankContacts::TankContacts(const TankConfig& tank, const VehicleConfig& vehicle)
    : bt_(std::make_unique<BulletWorld>()), half_size_B_m_(0.5 * vehicle.size_m) {
  const Vec3 half_inner = 0.5 * tank.size_m;
  const double t = tank.wall_thickness_m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side : {-1, 1}) {
      // Each wall overlaps its neighbours at the edges so that corners are closed.
      Vec3 half = half_inner + Vec3::Constant(t);
      half[axis] = 0.5 * t;
      Vec3 centre = tank.center_m;
      centre[axis] += side * (half_inner[axis] + 0.5 * t);
      auto shape = std::make_unique<btBoxShape>(to_bt(half));
      auto obj = std::make_unique<btCollisionObject>();
      obj->setCollisionShape(shape.get());
      obj->setWorldTransform(btTransform(btQuaternion::getIdentity(), to_bt(centre)));
      obj->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
      // Static walls never move: keep them out of the per-step AABB update.
      obj->setActivationState(ISLAND_SLEEPING);
      bt_->world.addCollisionObject(obj.get());
      bt_->shapes.push_back(std::move(shape));
      bt_->walls.push_back(std::move(obj));
    }
  }
  // The box-box detector uses the full half extents (margin included), so corners are sharp.
  auto box = std::make_unique<btBoxShape>(to_bt(half_size_B_m_));
  bt_->vehicle = std::make_unique<btCollisionObject>();
  bt_->vehicle->setCollisionShape(box.get());
  bt_->vehicle->setCollisionFlags(btCollisionObject::CF_KINEMATIC_OBJECT);
  bt_->vehicle->setActivationState(DISABLE_DEACTIVATION);
  bt_->world.addCollisionObject(bt_->vehicle.get());
  bt_->shapes.push_back(std::move(box));
  bt_->world.setForceUpdateAllAabbs(false);

  const Vec3 margin = Vec3::Constant(tank.contact.margin_m);
  inner_lo_N_m_ = tank.center_m - half_inner + margin;
  inner_hi_N_m_ = tank.center_m + half_inner - margin;
  bound_radius_m_ = half_size_B_m_.norm();
}

TankContacts::~TankContacts() = default;

double TankContacts::detect(const RigidBodyState& x, ContactSet& out, double dt_s) {
  out.count = 0;
  // How far any point of the box can move in this step (L1 norms bound the L2 ones).
  const double reach_m = (x.v_B_mps.lpNorm<1>() + x.w_B_radps.lpNorm<1>() * bound_radius_m_) * dt_s;
  // Cheapest interior test first: the bounding sphere, no rotation needed.
  const double clearance_m = std::min((x.p_N_m - inner_lo_N_m_).minCoeff(),
                                      (inner_hi_N_m_ - x.p_N_m).minCoeff());
  if (clearance_m > bound_radius_m_ + reach_m) return 0.0;
  const Mat3 R_NB = x.q_NB.toRotationMatrix();
  // Interior test: the exact world AABB of the rotated box, grown by how far any of its points
  // can move in this step, inside the inner volume shrunk by the margin, touches no wall.
  const Vec3 half_N = R_NB.cwiseAbs() * half_size_B_m_;
  if (((x.p_N_m - half_N).array() - reach_m > inner_lo_N_m_.array()).all() &&
      ((x.p_N_m + half_N).array() + reach_m < inner_hi_N_m_.array()).all()) {
    return 0.0;
  }
  // Bullet is asked about the pose one step ahead (speculative contacts): a point that will
  // enter a wall during this step is found before it does, enters as a gap, and starts pushing
  // the moment it closes. Detecting only at the current pose lets a point sink up to v dt
  // with no force, which a spring then returns as energy that was never put in.
  const Vec3 p_pred = x.p_N_m + R_NB * x.v_B_mps * dt_s;
  // First order in dt for the attitude (q + 1/2 q (x) [0, w dt]) is ample for a look-ahead.
  const Quat dq(1.0, 0.5 * dt_s * x.w_B_radps.x(), 0.5 * dt_s * x.w_B_radps.y(),
                0.5 * dt_s * x.w_B_radps.z());
  const Mat3 R_pred = (x.q_NB * dq).normalized().toRotationMatrix();
  ++bullet_queries_;
  const Quat qb(R_pred);
  bt_->vehicle->setWorldTransform(
      btTransform(btQuaternion(qb.x(), qb.y(), qb.z(), qb.w()), to_bt(p_pred)));
  bt_->world.performDiscreteCollisionDetection();

  double deepest = 0.0;
  btDispatcher* dispatcher = bt_->world.getDispatcher();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    const bool vehicle_is_a = manifold->getBody0() == bt_->vehicle.get();
    if (!vehicle_is_a && manifold->getBody1() != bt_->vehicle.get()) continue;
    for (int i = 0; i < manifold->getNumContacts() && out.count < ContactSet::kMaxPoints; ++i) {
      const btManifoldPoint& pt = manifold->getContactPoint(i);
      // m_normalWorldOnB points from B towards A; we want it pointing away from the wall.
      const Vec3 n = (to_eigen(pt.m_normalWorldOnB) * (vehicle_is_a ? 1.0 : -1.0)).normalized();
      const Vec3 p_at_pred = to_eigen(vehicle_is_a ? pt.getPositionWorldOnA()
                                                   : pt.getPositionWorldOnB());
      ContactPoint& c = out.points[out.count++];
      c.n_N = n;
      c.r_B_m = R_pred.transpose() * (p_at_pred - p_pred);
      c.p0_N_m = x.p_N_m + R_NB * c.r_B_m;  // the same vehicle point, now
      // Penetration at the predicted pose, carried back along the normal to the current one.
      // Persistent manifolds also keep points that have separated (distance > 0) until they
      // pass the breaking threshold; those are gaps and push only if they close.
      c.depth0_m = -pt.getDistance() + n.dot(p_at_pred - c.p0_N_m);
      deepest = std::max(deepest, c.depth0_m);
    }
  }
  return deepest;
}

}  // namespace auvtune::engine
