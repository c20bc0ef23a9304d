// Tank walls: Bullet detects, the spring-damper law pushes (dynamics.hpp). Checked against
// the box geometry computed here independently of Bullet.
#include <gtest/gtest.h>

#include <numbers>

#include "io/config_json.hpp"
#include "runner.hpp"

namespace auvtune::engine {
namespace {

Config load(const char* scenario) {
  return io::load_config({std::string(AUVTUNE_SOURCE_DIR) + "/config", scenario, {}});
}

// Deepest excursion of any vehicle corner beyond the tank's inner faces (<= 0: fully inside).
double corner_penetration_m(const Config& c, const RigidBodyState& x) {
  const Mat3 R = x.q_NB.toRotationMatrix();
  const Vec3 half = 0.5 * c.vehicle.size_m;
  const Vec3 lo = c.tank.center_m - 0.5 * c.tank.size_m, hi = c.tank.center_m + 0.5 * c.tank.size_m;
  double worst = -1e9;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 r_B(corner & 1 ? half.x() : -half.x(), corner & 2 ? half.y() : -half.y(),
                   corner & 4 ? half.z() : -half.z());
    const Vec3 p = x.p_N_m + R * r_B;
    worst = std::max(worst, ((p - hi).cwiseMax(lo - p)).maxCoeff());
  }
  return worst;
}

TEST(Tank, BumpScenarioStaysInsideWithPenetrationBelow5mm) {
  for (auto kind : {ControllerKind::kPid, ControllerKind::kAdaptive}) {
    Config c = load("tank-bump");
    c.controller = kind;
    Simulation sim(c);
    double worst_m = -1.0;
    long in_contact = 0;
    while (!sim.done()) {
      if (const ControlSample* s = sim.step()) in_contact += s->contact;
      worst_m = std::max(worst_m, corner_penetration_m(c, sim.state()));
    }
    EXPECT_FALSE(sim.fault()) << to_string(kind);
    EXPECT_GT(in_contact, 1000) << to_string(kind) << ": the scenario is meant to hit walls";
    EXPECT_GT(worst_m, 0.0) << to_string(kind);
    EXPECT_LT(worst_m, 5e-3) << to_string(kind);
    // Bullet's box-box depth agrees with the geometry (both sample the same states).
    EXPECT_NEAR(sim.max_penetration_m(), worst_m, 5e-4) << to_string(kind);
  }
}

// Free flight at 0.5 m/s straight into the +x wall: no thrust, no drag, no control torque.
Config head_on(double damping_Nspm) {
  Config c = load("tank-bump");
  c.vehicle.drag_linear_Nspm.setZero();
  c.vehicle.drag_quadratic_Ns2pm2.setZero();
  c.vehicle.surge_gain_Nspm = 0.0;
  c.controllers.pid.kp.setZero();
  c.controllers.pid.kd.setZero();
  c.controllers.pid.ki.setZero();
  c.scenario.schedule = {ScheduleRow{0.0, 0.0, 0.0, 0.0, 0.0}};
  c.scenario.initial.position_m = Vec3(1.0, 0.0, 0.0);
  c.scenario.initial.velocity_mps = Vec3(0.5, 0.0, 0.0);
  c.scenario.duration_s = 4.0;
  c.tank.contact.damping_Nspm = damping_Nspm;
  return c;
}

TEST(Tank, HeadOnHitNeverGainsKineticEnergy) {
  const Config c = head_on(2000.0);
  Simulation sim(c);
  const double ke0 = kinetic_energy_J(c.vehicle, sim.state());
  double ke_max = ke0;
  long contact = 0;
  while (!sim.done()) {
    if (const ControlSample* s = sim.step()) contact += s->contact;
    ke_max = std::max(ke_max, kinetic_energy_J(c.vehicle, sim.state()));
  }
  ASSERT_GT(contact, 0);
  EXPECT_LE(ke_max, ke0 * (1.0 + 1e-12));
  const double ke_end = kinetic_energy_J(c.vehicle, sim.state());
  EXPECT_LT(ke_end, 0.9 * ke0);                // the damper took energy out
  EXPECT_LT(sim.state().v_B_mps.x(), 0.0);     // and the vehicle moves away from the wall
  // A face-on hit is symmetric: no spurious spin.
  EXPECT_LT(sim.state().w_B_radps.norm(), 1e-6);
}

TEST(Tank, UndampedHitIsElasticToIntegrationAccuracy) {
  const Config c = head_on(0.0);
  Simulation sim(c);
  const double ke0 = kinetic_energy_J(c.vehicle, sim.state());
  double ke_max = ke0;
  while (!sim.done()) {
    sim.step();
    ke_max = std::max(ke_max, kinetic_energy_J(c.vehicle, sim.state()));
  }
  // The force switches on inside an RK4 step, where the derivative has a kink; measured here
  // that costs +0.25 % of the energy per undamped impact (with detection at the current pose
  // instead of speculative it was +5 %). Any damping removes far more than that.
  const double ke_end = kinetic_energy_J(c.vehicle, sim.state());
  EXPECT_NEAR(ke_end, ke0, 5e-3 * ke0);
  EXPECT_LE(ke_max, ke0 * (1.0 + 5e-3));
  EXPECT_NEAR(sim.state().v_B_mps.x(), -0.5, 2e-3);
}

TEST(Tank, ObliqueHitGivesContactTorque) {
  Config c = head_on(2000.0);
  c.scenario.initial.euler_deg = Vec3(0.0, 0.0, 30.0);
  c.scenario.initial.velocity_mps = Vec3(0.5 * std::cos(M_PI / 6), -0.5 * std::sin(M_PI / 6), 0.0);
  Simulation sim(c);  // velocity along +x in NED, body yawed 30 deg: a corner hits first
  while (!sim.done()) sim.step();
  EXPECT_GT(sim.contact_steps(), 0);
  EXPECT_GT(std::abs(sim.state().w_B_radps.z()), 0.05);  // the corner impact spun it
}

TEST(Tank, HardPushNeverPassesTheWall) {
  Config c = load("tank-bump");
  c.scenario.schedule = {ScheduleRow{0.0, 3.0, 0.0, 0.0, 0.0}};  // 3 m/s demanded into +x
  c.scenario.duration_s = 10.0;
  Simulation sim(c);
  double worst_m = -1.0;
  while (!sim.done()) {
    sim.step();
    worst_m = std::max(worst_m, corner_penetration_m(c, sim.state()));
  }
  EXPECT_FALSE(sim.fault());
  EXPECT_GT(worst_m, 0.0);
  EXPECT_LT(worst_m, 5e-3);
  EXPECT_LT(sim.state().p_N_m.x() + 0.5 * c.vehicle.size_m.x(), 2.0 + 5e-3);
}

TEST(Tank, ContactsOffLetsTheVehiclePassTheWall) {
  // The converse, so that the test above cannot pass without the walls.
  Config c = load("tank-bump");
  c.scenario.schedule = {ScheduleRow{0.0, 3.0, 0.0, 0.0, 0.0}};
  c.scenario.duration_s = 10.0;
  c.physics.contacts = false;
  Simulation sim(c);
  while (!sim.done()) sim.step();
  EXPECT_GT(sim.state().p_N_m.x(), 2.5);
}

}  // namespace
}  // namespace auvtune::engine
