// The JSON Schema documents of the channels (channels.hpp). The auvtune.* ones describe the
// messages that channels.cpp writes; the foxglove.* ones are written out field by field after
// the JSON schemas Foxglove publishes for those types (the same properties, types, titles,
// bounds, enumerations and required lists; the descriptions are ours).
#include <map>
#include <stdexcept>
#include <utility>

#include "io/foxglove/channels.hpp"

namespace auvtune::io::foxglove {
namespace {

using Props = std::vector<std::pair<std::string, Json>>;

Json number(const std::string& description) {
  return {{"type", "number"}, {"description", description}};
}
Json integer(const std::string& description) {
  return {{"type", "integer"}, {"description", description}};
}
Json boolean(const std::string& description) {
  return {{"type", "boolean"}, {"description", description}};
}
Json string(const std::string& description) {
  return {{"type", "string"}, {"description", description}};
}
// A number that may be null (a figure that is not defined, as results_json writes it).
Json nullable_number(const std::string& description) {
  return {{"type", Json::array({"number", "null"})}, {"description", description}};
}
Json array_of(Json items, const std::string& description) {
  return {{"type", "array"}, {"items", std::move(items)}, {"description", description}};
}

// An object whose properties are all required unless `required` lists them.
Json object(const std::string& title, const std::string& description, const Props& props,
            std::vector<std::string> required = {}, bool all_required = true) {
  Json j;
  if (!title.empty()) j["title"] = title;
  j["description"] = description;
  j["type"] = "object";
  j["properties"] = Json::object();
  for (const auto& [k, v] : props) {
    j["properties"][k] = v;
    if (all_required) required.push_back(k);
  }
  j["required"] = required;
  return j;
}

// Foxglove's time and duration objects: {sec, nsec}, no required list.
Json time_object(const std::string& description) {
  return {{"type", "object"},
          {"title", "time"},
          {"properties",
           {{"sec", {{"type", "integer"}, {"minimum", 0}, {"description", "Whole seconds, s"}}},
            {"nsec",
             {{"type", "integer"},
              {"minimum", 0},
              {"maximum", 999999999},
              {"description", "Nanoseconds past sec, ns"}}}}},
          {"description", description}};
}
Json duration_object(const std::string& description) {
  return {{"type", "object"},
          {"title", "duration"},
          {"properties",
           {{"sec", {{"type", "integer"}, {"description", "Whole seconds, s"}}},
            {"nsec",
             {{"type", "integer"},
              {"minimum", 0},
              {"maximum", 999999999},
              {"description", "Nanoseconds past sec, ns"}}}}},
          {"description", description}};
}

// A titled enumeration ({"title", "description", "oneOf": [{"title", "const", "description"}]}).
Json enumeration(const std::string& title, const std::string& description,
                 const std::vector<std::pair<std::string, std::string>>& values) {
  Json one_of = Json::array();
  int k = 0;
  for (const auto& [name, d] : values)
    one_of.push_back({{"title", name}, {"const", k++}, {"description", d}});
  return {{"title", title}, {"description", description}, {"oneOf", std::move(one_of)}};
}

// Three numbers under the given keys, each with the unit in its description.
Json triple(const std::string& description, const std::string& unit,
            const std::array<const char*, 3>& keys, const std::array<const char*, 3>& what,
            const std::string& title = "") {
  Props p;
  for (int i = 0; i < 3; ++i) p.push_back({keys[i], number(std::string(what[i]) + ", " + unit)});
  return object(title, description, p);
}
Json xyz(const std::string& description, const std::string& unit, const std::string& frame) {
  return triple(description, unit, {"x", "y", "z"},
                {frame == "NED" ? "north" : "x (body, forward)",
                 frame == "NED" ? "east" : "y (body, starboard)",
                 frame == "NED" ? "down" : "z (body, down)"});
}
Json euler_deg(const std::string& description) {
  return triple(description, "deg", {"roll", "pitch", "yaw"},
                {"roll phi (about x)", "pitch theta (about y)", "yaw psi (about z), ZYX order"});
}
Json quaternion_wxyz(const std::string& description) {
  return object("", description,
                {{"w", number("scalar part, dimensionless")},
                 {"x", number("x of the vector part, dimensionless")},
                 {"y", number("y of the vector part, dimensionless")},
                 {"z", number("z of the vector part, dimensionless")}});
}

// Foxglove's geometry types, as they appear inline in its schemas.
Json fg_vector3(const std::string& description, const std::string& unit = "") {
  const std::string u = unit.empty() ? "" : ", " + unit;
  return object("foxglove.Vector3", description,
                {{"x", number("x component" + u)}, {"y", number("y component" + u)},
                 {"z", number("z component" + u)}});
}
Json fg_quaternion(const std::string& description) {
  return object("foxglove.Quaternion", description,
                {{"x", number("x value")}, {"y", number("y value")}, {"z", number("z value")},
                 {"w", number("w value")}});
}
Json fg_pose(const std::string& description) {
  return object("foxglove.Pose", description,
                {{"position", fg_vector3("Position in the entity's frame", "m")},
                 {"orientation", fg_quaternion("Orientation in the entity's frame")}});
}
Json fg_color(const std::string& description) {
  return object("foxglove.Color", description,
                {{"r", number("Red, 0 to 1")}, {"g", number("Green, 0 to 1")},
                 {"b", number("Blue, 0 to 1")}, {"a", number("Alpha (opacity), 0 to 1")}});
}
Json fg_point3() {
  return object("foxglove.Point3", "A point in 3D space",
                {{"x", number("x coordinate, m")}, {"y", number("y coordinate, m")},
                 {"z", number("z coordinate, m")}});
}
Json index_array(const std::string& description) {
  return array_of({{"type", "integer"}, {"minimum", 0}}, description);
}

Json fg_frame_transform() {
  return object("foxglove.FrameTransform",
                "The pose of a child frame in a parent frame: ned -> base_link is the vehicle, "
                "ned -> base_link_desired the desired attitude R_d(t) at the vehicle's position",
                {{"timestamp", time_object("Simulated time of the transform")},
                 {"parent_frame_id", string("Parent frame (ned: north, east, down)")},
                 {"child_frame_id", string("Child frame (base_link or base_link_desired)")},
                 {"translation", fg_vector3("Origin of the child frame in the parent frame", "m")},
                 {"rotation", fg_quaternion("Orientation of the child frame in the parent frame "
                                            "(body to NED)")}});
}

Json fg_log() {
  return object(
      "foxglove.Log", "An event of the run: contact with the tank, the fault that ended it",
      {{"timestamp", time_object("Simulated time of the event")},
       {"level", enumeration("foxglove.LogLevel", "Log level",
                             {{"UNKNOWN", "Unknown log level"},
                              {"DEBUG", "Debug log level"},
                              {"INFO", "Info log level"},
                              {"WARNING", "Warning log level"},
                              {"ERROR", "Error log level"},
                              {"FATAL", "Fatal log level"}})},
       {"message", string("What happened")},
       {"name", string("Process or node name (auvtune)")},
       {"file", string("Filename (empty)")},
       {"line", {{"type", "integer"}, {"minimum", 0}, {"description", "Line number (0)"}}}});
}

Json fg_scene_update() {
  const Json arrow = object(
      "foxglove.ArrowPrimitive", "An arrow",
      {{"pose", fg_pose("Tail position and orientation (identity points along +x)")},
       {"shaft_length", number("Shaft length, m")},
       {"shaft_diameter", number("Shaft diameter, m")},
       {"head_length", number("Head length, m")},
       {"head_diameter", number("Head diameter, m")},
       {"color", fg_color("Colour of the arrow")}});
  const Json cube = object("foxglove.CubePrimitive", "A cube or rectangular prism",
                           {{"pose", fg_pose("Centre and orientation of the cube")},
                            {"size", fg_vector3("Size along each axis", "m")},
                            {"color", fg_color("Colour of the cube")}});
  const Json sphere = object("foxglove.SpherePrimitive", "A sphere or ellipsoid",
                             {{"pose", fg_pose("Centre and orientation of the sphere")},
                              {"size", fg_vector3("Diameter along each axis", "m")},
                              {"color", fg_color("Colour of the sphere")}});
  const Json cylinder = object(
      "foxglove.CylinderPrimitive", "A cylinder, elliptic cylinder or truncated cone",
      {{"pose", fg_pose("Centre and orientation of the cylinder")},
       {"size", fg_vector3("Size of the bounding box", "m")},
       {"bottom_scale", number("Bottom face diameter over the bounding box's, 0 to 1")},
       {"top_scale", number("Top face diameter over the bounding box's, 0 to 1")},
       {"color", fg_color("Colour of the cylinder")}});
  const Json line = object(
      "foxglove.LinePrimitive", "Points joined by lines",
      {{"type", enumeration("foxglove.LineType", "How the points are joined",
                            {{"LINE_STRIP", "Each point joined to the next"},
                             {"LINE_LOOP", "As LINE_STRIP, and the last joined to the first"},
                             {"LINE_LIST", "Each pair of points is one segment"}})},
       {"pose", fg_pose("Origin of the points")},
       {"thickness", number("Line thickness, m (or pixels when scale_invariant)")},
       {"scale_invariant", boolean("Thickness in screen pixels (true) or metres (false)")},
       {"points", array_of(fg_point3(), "Points along the line")},
       {"color", fg_color("Colour of the whole line, unless colors is non-empty")},
       {"colors", array_of(fg_color("A colour"), "Per-point colours (empty, or one per point)")},
       {"indices", index_array("Indices into points and colors (empty: all, in order)")}});
  const Json triangles = object(
      "foxglove.TriangleListPrimitive", "A set of triangles",
      {{"pose", fg_pose("Origin of the triangles")},
       {"points", array_of(fg_point3(), "Vertices, three per triangle unless indices is set")},
       {"color", fg_color("Colour of the whole shape, unless colors is non-empty")},
       {"colors", array_of(fg_color("A colour"), "Per-vertex colours (empty, or one per point)")},
       {"indices", index_array("Indices into points and colors (empty: all, in order)")}});
  const Json text = object(
      "foxglove.TextPrimitive", "A text label",
      {{"pose", fg_pose("Centre and orientation of the text")},
       {"billboard", boolean("Always face the camera (true) or follow pose.orientation (false)")},
       {"font_size", number("Font size, m (or pixels when scale_invariant)")},
       {"scale_invariant", boolean("Font size in screen pixels (true) or metres (false)")},
       {"color", fg_color("Colour of the text")},
       {"text", string("Text")}});
  const Json model = object(
      "foxglove.ModelPrimitive", "A 3D model, embedded or from a URL",
      {{"pose", fg_pose("Origin of the model")},
       {"scale", fg_vector3("Scale factor along each axis, dimensionless")},
       {"color", fg_color("Colour of the whole model when override_color")},
       {"override_color", boolean("Use color instead of the model's own materials")},
       {"url", string("URL of the model file (empty: data is used)")},
       {"media_type", string("Media type of data (model/obj here)")},
       {"data", {{"type", "string"},
                 {"contentEncoding", "base64"},
                 {"description", "The embedded model file, base64"}}}});
  const Json key_value = object("foxglove.KeyValuePair", "A key and its value",
                                {{"key", string("Key")}, {"value", string("Value")}});
  const Json entity = object(
      "foxglove.SceneEntity", "A visual element made of primitives in one frame",
      {{"timestamp", time_object("Simulated time of the entity")},
       {"frame_id", string("Frame of reference (ned or base_link)")},
       {"id", string("Identifier; a later entity with the same id replaces it")},
       {"lifetime", duration_object("How long the entity is shown (zero: until replaced)")},
       {"frame_locked", boolean("Follow frame_id as it moves (true) or stay where published")},
       {"metadata", array_of(key_value, "Metadata of the entity")},
       {"arrows", array_of(arrow, "Arrow primitives")},
       {"cubes", array_of(cube, "Cube primitives")},
       {"spheres", array_of(sphere, "Sphere primitives")},
       {"cylinders", array_of(cylinder, "Cylinder primitives")},
       {"lines", array_of(line, "Line primitives")},
       {"triangles", array_of(triangles, "Triangle list primitives")},
       {"texts", array_of(text, "Text primitives")},
       {"models", array_of(model, "Model primitives")}});
  const Json deletion = object(
      "foxglove.SceneEntityDeletion", "Removes entities published before",
      {{"timestamp", time_object("Only matching entities older than this are removed")},
       {"type", enumeration("foxglove.SceneEntityDeletionType", "What to remove",
                            {{"MATCHING_ID", "The entity of this topic with the given id"},
                             {"ALL", "Every entity of this topic"}})},
       {"id", string("The id to remove, with MATCHING_ID")}});
  return object("foxglove.SceneUpdate",
                "The tank walls (entity tank, frame ned) and the vehicle (entity vehicle, frame "
                "base_link)",
                {{"deletions", array_of(deletion, "Entities to remove")},
                 {"entities", array_of(entity, "Entities to add or replace")}});
}

// The auvtune.* schemas. `t` is the message's log time in seconds.
Props stamp() { return {{"t", number("Simulated time of the sample, s")}}; }

Json state_schema() {
  Props p = stamp();
  p.push_back({"segment", integer("Index of the active setpoint segment (schedule row)")});
  p.push_back({"attitude",
               object("", "Attitude of the body in NED (R)",
                      {{"quaternion", quaternion_wxyz("Unit quaternion q_NB, body to NED")},
                       {"euler_deg", euler_deg("ZYX Euler angles of R, deg")}})});
  p.push_back({"attitude_desired",
               object("", "Desired attitude R_d(t)",
                      {{"euler_deg", euler_deg("ZYX Euler angles of R_d(t), deg")}})});
  p.push_back({"error_deg", number("Geodesic angle between R and R_d(t), deg")});
  p.push_back({"rates_radps", triple("Body angular rates", "rad/s", {"p", "q", "r"},
                                     {"roll rate p", "pitch rate q", "yaw rate r"})});
  p.push_back({"position_m", xyz("Position of the body origin in NED", "m", "NED")});
  p.push_back({"velocity_mps", triple("Body linear velocity", "m/s", {"u", "v", "w"},
                                      {"surge u", "sway v", "heave w"})});
  p.push_back({"torque_Nm", xyz("The controller's torque command after its saturation (the "
                                "CSV's tau_x, tau_y, tau_z), body axes", "N m", "body")});
  p.push_back({"torque_demanded_Nm",
               xyz("Torque asked of the actuators, body axes (with thrusters: before any "
                   "clipping; the command otherwise)", "N m", "body")});
  p.push_back({"torque_achieved_Nm",
               xyz("Torque the actuators produced, body axes (equal to the command with "
                   "MODEL.md's plant)", "N m", "body")});
  p.push_back({"contact", boolean("Some point of the vehicle penetrates a tank wall")});
  p.push_back({"saturated", boolean("The controller clipped some axis of its torque")});
  std::vector<std::string> required;
  for (const auto& [k, v] : p) required.push_back(k);
  // Present only when those parts of the plant are on (PLANT.md).
  p.push_back({"measured",
               object("", "What the controller saw (sensors on)",
                      {{"euler_deg", euler_deg("ZYX Euler angles of the measured attitude, deg")},
                       {"rates_radps", triple("Measured body rates", "rad/s", {"p", "q", "r"},
                                              {"roll rate p", "pitch rate q", "yaw rate r"})}})});
  p.push_back({"torque_disturbance_Nm",
               xyz("Disturbance torque (pulses and waves), body axes", "N m", "body")});
  p.push_back({"current_ned_mps", triple("Water current velocity in NED", "m/s", {"n", "e", "d"},
                                         {"north", "east", "down"})});
  return object("auvtune.State",
                "One control sample of the run (the quantities of the run CSV, and more); "
                "measured, torque_disturbance_Nm and current_ned_mps appear when the plant has "
                "sensors, disturbances or a current. Numbers have at most 9 decimals, except "
                "attitude.euler_deg and attitude_desired.euler_deg: the shortest text of the "
                "engine's double",
                p, required, false);
}

Json setpoint_schema() {
  Props p = stamp();
  p.push_back({"segment", integer("Index of the active setpoint segment (schedule row)")});
  p.push_back({"surge_mps", number("Desired surge speed u_d, m/s")});
  p.push_back({"attitude",
               object("", "Desired attitude R_d(t)",
                      {{"quaternion", quaternion_wxyz("Unit quaternion q_ND, desired to NED")},
                       {"euler_deg", euler_deg("ZYX Euler angles of R_d(t), deg")}})});
  p.push_back({"rate_radps", triple("Desired angular velocity w_d in the desired frame",
                                    "rad/s", {"x", "y", "z"}, {"x", "y", "z"})});
  p.push_back({"acceleration_radps2",
               triple("Desired angular acceleration dw_d in the desired frame", "rad/s^2",
                      {"x", "y", "z"}, {"x", "y", "z"})});
  p.push_back({"target",
               object("", "The segment's row: where the move ends",
                      {{"quaternion", quaternion_wxyz("Unit quaternion of the row's attitude")}})});
  return object("auvtune.Setpoint", "The setpoint at one control sample (MODEL.md Setpoints)", p);
}

Json axis_metrics_schema(const std::string& axis) {
  return object(
      "", "Step response about " + axis + " (null figures: the axis's setpoint did not change)",
      {{"defined", boolean("The axis's setpoint changed at the segment start")},
       {"step_deg", number("Change of the setpoint at the segment start, deg")},
       {"settling_2pct_s", nullable_number("Settling time into 2 % of the step, s (null: not settled)")},
       {"settling_5pct_s", nullable_number("Settling time into 5 % of the step, s (null: not settled)")},
       {"rise_s", nullable_number("Rise time, 10 % to 90 % of the step, s")},
       {"overshoot_pct", nullable_number("Overshoot beyond the target, % of the step")},
       {"steady_state_error_deg", number("Mean error over the segment's last 0.5 s, deg")},
       {"iae_deg_s", number("Integral of |error|, deg s")},
       {"ise_deg2_s", number("Integral of error^2, deg^2 s")},
       {"itae_deg_s2", number("Integral of t |error|, deg s^2")}});
}

Json metrics_schema() {
  return object(
      "auvtune.SegmentMetrics",
      "Step-response and effort metrics of one setpoint segment, published at its end "
      "(MODEL.md Metrics; the segments of the run's metrics table)",
      {{"controller", string("pid or adaptive")},
       {"index", integer("Segment index (schedule row)")},
       {"t_start_s", number("Segment start, s")},
       {"t_end_s", number("Segment end, s")},
       {"target_deg", array_of(number("deg"), "Target (roll, pitch, yaw), deg")},
       {"settling_2pct_s", nullable_number("Whole-attitude settling into 2 %, s (null: not settled)")},
       {"settling_5pct_s", nullable_number("Whole-attitude settling into 5 %, s (null: not settled)")},
       {"max_overshoot_pct", nullable_number("Largest overshoot of the defined axes, %")},
       {"axes", object("", "Per axis",
                       {{"roll", axis_metrics_schema("roll")},
                        {"pitch", axis_metrics_schema("pitch")},
                        {"yaw", axis_metrics_schema("yaw")}})},
       {"geodesic_iae_deg_s", number("Integral of the geodesic error, deg s")},
       {"geodesic_ise_deg2_s", number("Integral of the geodesic error squared, deg^2 s")},
       {"geodesic_itae_deg_s2", number("Integral of t times the geodesic error, deg s^2")},
       {"final_error_deg", number("Geodesic error at the segment's last sample, deg")},
       {"control_energy_N2m2s", number("Integral of |tau|^2, N^2 m^2 s")},
       {"peak_torque_Nm", number("Largest |tau|, N m")},
       {"peak_torque_axis_Nm", array_of(number("N m"), "Largest |tau| per axis, N m")},
       {"saturated_share", number("Share of samples with a clipped axis, 0 to 1")},
       {"contact_share", number("Share of samples in contact, 0 to 1")},
       {"samples", integer("Control samples in the segment")}});
}

Json theta_hat_schema() {
  Props p = stamp();
  p.push_back(
      {"theta_hat",
       object("", "The adaptive law's estimate Theta-hat (14) = (I_xx, a_p, I_yy, a_q, I_zz, a_r)",
              {{"I_xx_kgm2", number("Inertia estimate about x, kg m^2")},
               {"a_p_Nms2", number("Quadratic roll damping estimate, N m s^2")},
               {"I_yy_kgm2", number("Inertia estimate about y, kg m^2")},
               {"a_q_Nms2", number("Quadratic pitch damping estimate, N m s^2")},
               {"I_zz_kgm2", number("Inertia estimate about z, kg m^2")},
               {"a_r_Nms2", number("Quadratic yaw damping estimate, N m s^2")}})});
  p.push_back({"restoring_hat_Nm", number("Restoring coefficient estimate z_b B, N m")});
  return object("auvtune.ThetaHat", "The adaptive controller's parameter estimates", p);
}

Json thrusters_schema() {
  Props p = stamp();
  p.push_back({"thrust_N", array_of(number("thrust, N"), "Thrust F_k of each thruster, N")});
  p.push_back({"at_limit", array_of(boolean("thruster k at its limit"), "Thruster k's allocation was clipped")});
  p.push_back({"force_achieved_N", xyz("Force the thrusters produced, body axes", "N", "body")});
  p.push_back({"torque_demanded_Nm",
               xyz("Torque asked of the thrusters, body axes", "N m", "body")});
  p.push_back({"torque_achieved_Nm",
               xyz("Torque the thrusters produced (B F), body axes", "N m", "body")});
  return object("auvtune.Thrusters", "The thruster plant at one control sample (PLANT.md 6)", p);
}

std::array<std::string, kChannelCount> build_schemas() {
  std::array<std::string, kChannelCount> s;
  auto put = [&](Channel c, Json j) {
    j["$comment"] = "auvtune " + std::string(spec(c).topic);
    s[static_cast<int>(c)] = j.dump();
  };
  put(Channel::kState, state_schema());
  put(Channel::kSetpoint, setpoint_schema());
  put(Channel::kMetrics, metrics_schema());
  put(Channel::kThetaHat, theta_hat_schema());
  put(Channel::kThrusters, thrusters_schema());
  put(Channel::kEvents, fg_log());
  put(Channel::kTf, fg_frame_transform());
  put(Channel::kScene, fg_scene_update());
  return s;
}

}  // namespace

const std::string& schema_text(Channel c) {
  static const std::array<std::string, kChannelCount> schemas = build_schemas();
  return schemas.at(static_cast<int>(c));
}

}  // namespace auvtune::io::foxglove
