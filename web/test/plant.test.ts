import { describe, expect, it } from "vitest";
import { checkPlantNumber, describeAllocation, disturbanceOn, getPath, livePlantOverrides, PART_SPECS, plantShape, setPath, thrustLimits, validatePart, type Plant } from "../src/plant";

// GET /api/plant of paper-table4 (every part off; PLANT.md 6's default layout).
const th = (x: number, y: number, z: number, dx: number, dy: number, dz: number) => ({ position_m: [x, y, z], direction: [dx, dy, dz], min_N: -40, max_N: 50, time_constant_s: 0.05 });
const s = Math.SQRT1_2;
const plant = {
  hydrostatics: { enabled: false, buoyancy_N: 156.96, buoyancy_from: "vehicle", r_B_m: [0, 0, -0.02] },
  added_mass: { enabled: false, A1_kg: [4, 12, 14], A2_kgm2: [0.06, 0.09, 0.08] },
  current: { enabled: false, velocity_ned_mps: [0, 0, 0], gauss_markov: { sigma_mps: 0, tau_s: 10, seed: 1 } },
  disturbance: { bias_Nm: [0, 0, 0], pulses: [], wave: [], random: { sigma_Nm: 0, tau_s: 10, seed: 1 } },
  sensors: { enabled: false, gyro_sigma_radps: 0, gyro_bias_walk_radps_sqrt_s: 0, attitude_sigma_rad: 0, delay_samples: 0, seed: 1 },
  actuators: {
    model: "torque_box", torque_limit_Nm: 50,
    thrusters: [th(0.18, 0.15, 0, s, -s, 0), th(0.18, -0.15, 0, s, s, 0), th(-0.18, 0.15, 0, s, s, 0), th(-0.18, -0.15, 0, s, -s, 0), th(0.16, 0, 0, 0, 0, 1), th(-0.16, 0, 0, 0, 0, 1)],
    allocation: { thrusters: 6, rank: 5, unreachable: [[0, 0, 0, 0.9999999999999996, 0, 0]] },
  },
} as unknown as Plant;

describe("the plant's ranges and messages (as PUT /api/plant answers them)", () => {
  it("accepts every part of the defaults", () => {
    for (const spec of PART_SPECS) expect(validatePart(spec.key, plant[spec.key] as unknown as Record<string, unknown>)).toEqual([]);
  });

  it("names the field and the range with the server's words", () => {
    // Each message below is what the server answered for the same value.
    expect(validatePart("sensors", { gyro_sigma_radps: -1 })).toEqual([
      { field: "plant.sensors.gyro_sigma_radps", message: "plant.sensors.gyro_sigma_radps = -1 is out of range; valid: [0, 10] rad/s" },
    ]);
    expect(validatePart("sensors", { delay_samples: 1.5 })[0].message).toBe(
      "plant.sensors.delay_samples = 1.5 is not a whole number; valid: a whole number in [0, 10000]");
    expect(validatePart("hydrostatics", { r_B_m: [0, 20, 0] })[0]).toEqual({
      field: "plant.hydrostatics.r_B_m[1]", message: "plant.hydrostatics.r_B_m[1] = 20 is out of range; valid: [-10, 10] m" });
    expect(validatePart("current", { gauss_markov: { tau_s: 0 } })[0].message).toBe(
      "plant.current.gauss_markov.tau_s = 0 is out of range; valid: (0, 1000000] s");
    expect(validatePart("actuators", { torque_limit_Nm: 0 })[0].message).toBe(
      "plant.actuators.torque_limit_Nm = 0 is out of range; valid: (0, 10000] N m");
    expect(validatePart("current", { gauss_markov: { seed: -1 } })[0].message).toBe(
      "plant.current.gauss_markov.seed = -1 is out of range; valid: [0, 9.00719925474e+15]");
    expect(validatePart("sensors", { seed: 1.5 })[0].message).toBe(
      "plant.sensors.seed = 1.5 is not a whole number; valid: a whole number in [0, 9.00719925474e+15]");
    expect(validatePart("added_mass", { A1_kg: [1, 2, 1e6] })[0].message).toBe(
      "plant.added_mass.A1_kg[2] = 1000000 is out of range; valid: [0, 100000] kg");
    expect(validatePart("disturbance", { wave: [{ axis: 3, amplitude_Nm: 1, frequency_hz: 1, phase_deg: 0 }] })[0]).toEqual({
      field: "plant.disturbance.wave[0].axis", message: "plant.disturbance.wave[0].axis = 3 is out of range; valid: [0, 2]" });
  });

  it("checks pulse rows cell by cell, and leaves their order to the server", () => {
    const e = validatePart("disturbance", { pulses: [{ t_start: 5, t_end: 6, torque_Nm: [0, 2e4, 0] }] });
    expect(e.map((x) => x.field)).toEqual(["plant.disturbance.pulses[0].torque_Nm[1]"]);
    expect(validatePart("disturbance", { pulses: [{ t_start: 5, t_end: 4, torque_Nm: [0, 1, 0] }] })).toEqual([]);
  });

  it("quotes what was typed when it is not a number", () => {
    const spec = PART_SPECS.find((p) => p.key === "sensors")!.nums[0];
    expect(checkPlantNumber("plant.sensors.gyro_sigma_radps", NaN, spec, '"abc"')!.message).toBe(
      'plant.sensors.gyro_sigma_radps = "abc" is not a number; valid: [0, 10] rad/s');
  });
});

describe("which parts are on", () => {
  it("the defaults: the paper's plant", () => {
    expect(plantShape(plant)).toMatchObject({ sensors: false, thrusters: 0, disturbance: false, current: false });
    expect(plantShape(null).key).toBe(plantShape(plant).key);
  });
  it("thrusters count their layout; any disturbance term counts", () => {
    const p = structuredClone(plant);
    p.actuators.model = "thrusters";
    p.sensors.enabled = true;
    expect(plantShape(p)).toMatchObject({ sensors: true, thrusters: 6 });
    expect(disturbanceOn({ ...p.disturbance, bias_Nm: [0, 0, 0.1] })).toBe(true);
    expect(disturbanceOn({ ...p.disturbance, pulses: [{ t_start: 1, t_end: 2, torque_Nm: [0, 0, 0] }] })).toBe(true);
    expect(disturbanceOn({ ...p.disturbance, random: { sigma_Nm: 1, tau_s: 1, seed: 1 } })).toBe(true);
    expect(disturbanceOn(p.disturbance)).toBe(false);
  });
});

describe("the layout", () => {
  it("says what the default layout cannot produce", () => {
    expect(describeAllocation(plant.actuators.allocation)).toBe("rank 5 of 6 with 6 thrusters; cannot produce: roll moment K");
    expect(describeAllocation({ thrusters: 8, rank: 6, unreachable: [] })).toBe("rank 6 of 6 with 8 thrusters; every direction reachable");
    expect(describeAllocation({ thrusters: 2, rank: 2, unreachable: [[0.6, 0, 0, 0.8, 0, 0]] })).toContain("(0.6, 0, 0, 0.8, 0, 0)");
  });
  it("merges equal thrust limits into one guide line each", () => {
    const lims = thrustLimits(plant.actuators.thrusters);
    expect(lims).toEqual([{ y: 50, kind: "max", which: [1, 2, 3, 4, 5, 6] }, { y: -40, kind: "min", which: [1, 2, 3, 4, 5, 6] }]);
    const mixed = structuredClone(plant.actuators.thrusters);
    mixed[4].max_N = 30;
    expect(thrustLimits(mixed).find((g) => g.y === 30)!.which).toEqual([5]);
  });
});

describe("paths inside a part", () => {
  it("reads and writes nested keys", () => {
    const o: Record<string, unknown> = {};
    setPath(o, "gauss_markov.tau_s", 3);
    setPath(o, "enabled", true);
    expect(o).toEqual({ gauss_markov: { tau_s: 3 }, enabled: true });
    expect(getPath(o, "gauss_markov.tau_s")).toBe(3);
    expect(getPath(o, "gauss_markov.seed")).toBeUndefined();
  });
});

describe("the live plant as experiment overrides", () => {
  it("sends every part whole, without the derived allocation or a buoyancy that follows the weight", () => {
    const o = livePlantOverrides(plant);
    expect(Object.keys(o)).toEqual(PART_SPECS.map((s) => `plant.${s.key}`));
    expect(o["plant.actuators"]).not.toHaveProperty("allocation");
    expect((o["plant.actuators"] as Plant["actuators"]).thrusters).toHaveLength(6);
    expect(o["plant.hydrostatics"]).not.toHaveProperty("buoyancy_N");
    const p = structuredClone(plant);
    p.hydrostatics.buoyancy_from = "explicit";
    expect((livePlantOverrides(p)["plant.hydrostatics"] as Plant["hydrostatics"]).buoyancy_N).toBe(156.96);
    expect(plant.actuators.allocation).toBeDefined(); // the source is left alone
  });
});
