// The OSMesa scene renderer: pictures come out at the asked size, things are drawn where the
// camera maths puts them, the vehicle's front is at +x, rendering is deterministic (across
// threads too), and a golden image catches rendering regressions.
//
// Golden image: tests/render/golden/scene_iso.png. After an intended change of the look, run
//   AUVTUNE_UPDATE_GOLDEN=1 ctest --test-dir build -R Scene.MatchesGoldenImage
// which rewrites the file in the source tree instead of comparing; look at it, then commit it.
// On a mismatch the test writes the picture it got next to the test binary
// (scene_iso.actual.png).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include "obj_mesh.hpp"
#include "scene_geometry.hpp"
#include "scene_renderer.hpp"
#include "so3.hpp"

namespace auvtune::render {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::filesystem::path kGolden =
    std::filesystem::path(AUVTUNE_SOURCE_DIR) / "tests/render/golden/scene_iso.png";

Eigen::Quaterniond euler_deg(double roll, double pitch, double yaw) {
  return engine::quat_from_euler_zyx(roll * kDeg, pitch * kDeg, yaw * kDeg);
}

// A fresh directory per test process for the meshes the tests write.
std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() /
             ("auvtune_test_scene_" + std::to_string(::getpid()) + "_" + info->name());
  std::filesystem::create_directories(dir);
  return dir;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

// The fixed scene of the golden image: a rolled, pitched and yawed vehicle, its desired
// attitude, a curving trail that ends at it and one contact point.
SceneFrame golden_frame() {
  SceneFrame f;
  f.p_N_m = Eigen::Vector3d(1.5, -1.0, 2.0);
  f.q_NB = euler_deg(12, -8, -25);
  f.q_NB_desired = euler_deg(0, 0, 10);
  for (int i = 0; i <= 40; ++i) {
    const double s = 1.0 - i / 40.0;  // 1 at the oldest point, 0 at the vehicle
    f.trail_N_m.push_back(f.p_N_m +
                          Eigen::Vector3d(-2.5 * s, 0.8 * std::sin(2.5 * s), 0.4 * s * s));
  }
  f.contacts_N_m.push_back(f.p_N_m + f.q_NB * Eigen::Vector3d(0.2625, 0.203, 0.1975));
  f.t_s = 12.5;
  return f;
}

// Lit yellow foam and orange nose: colours nothing else in the scene has.
bool is_vehicle_colour(Rgba c) { return c.r > 150 && c.g > 60 && c.b < 90 && c.r - c.b > 100; }
bool is_nose_orange(Rgba c) {
  return c.r > 150 && c.g > 0.25 * c.r && c.g < 0.6 * c.r && c.b < 0.2 * c.r;
}
bool is_probe_magenta(Rgba c) { return c.r > 90 && c.b > 90 && c.g < 60; }
bool is_trail(Rgba c) { return c.r > 200 && c.b > 120 && c.g < 130; }
bool is_marker_red(Rgba c) { return c.r > 170 && c.g < 70 && c.b < 90; }

struct Blob {
  long count = 0;
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();  // pixel centres, as project() counts
};

template <class Pred>
Blob find_blob(const Image& img, Pred pred, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = img.width;
  if (y1 < 0) y1 = img.height;
  Blob b;
  for (int y = std::max(0, y0); y < std::min(img.height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x1); ++x)
      if (pred(img.at(x, y))) {
        ++b.count;
        b.centroid_px += Eigen::Vector2d(x + 0.5, y + 0.5);
      }
  if (b.count) b.centroid_px /= double(b.count);
  return b;
}

bool any_near(const Image& img, Eigen::Vector2d p_px, int radius_px, bool (*pred)(Rgba)) {
  for (int dy = -radius_px; dy <= radius_px; ++dy)
    for (int dx = -radius_px; dx <= radius_px; ++dx) {
      const int x = int(std::floor(p_px.x())) + dx, y = int(std::floor(p_px.y())) + dy;
      if (img.contains(x, y) && pred(img.at(x, y))) return true;
    }
  return false;
}

// A probe "vehicle": a magenta cube off the body origin, and eight 1 mm black specks at the
// corners of the collision box so that fitting the mesh to the box leaves it unscaled.
const Eigen::Vector3d kProbeCentre_B_m(0.15, 0.10, -0.05);
constexpr double kProbeHalf_m = 0.04;

std::filesystem::path write_probe_mesh(const std::filesystem::path& dir) {
  write_text(dir / "probe.mtl", "newmtl probe\nKd 1 0 1\nnewmtl anchor\nKd 0 0 0\n");
  std::ostringstream obj;
  obj << "mtllib probe.mtl\n";
  int n = 0;
  auto vertex = [&](const Eigen::Vector3d& p) {
    obj << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    return ++n;
  };
  obj << "o anchors\nusemtl anchor\n";
  const engine::VehicleConfig vehicle;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d s(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
    const Eigen::Vector3d c = s.cwiseProduct(vehicle.size_m / 2);
    const int a = vertex(c), b = vertex(c - 0.001 * s.cwiseProduct(Eigen::Vector3d::UnitX())),
              d = vertex(c - 0.001 * s.cwiseProduct(Eigen::Vector3d::UnitY()));
    obj << "f " << a << ' ' << b << ' ' << d << '\n';
  }
  // The cube: faces without normals (the loader gives them flat ones).
  obj << "o probe\nusemtl probe\n";
  int corner[8];
  for (int k = 0; k < 8; ++k)
    corner[k] =
        vertex(kProbeCentre_B_m +
               kProbeHalf_m * Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1));
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces)
    obj << "f " << corner[f[0]] << ' ' << corner[f[1]] << ' ' << corner[f[2]] << ' ' << corner[f[3]]
        << '\n';
  write_text(dir / "probe.obj", obj.str());
  return dir / "probe.obj";
}

TEST(Scene, CameraNamesRoundTripAndUnknownIsNullopt) {
  for (auto c : {CameraPreset::kIso, CameraPreset::kSide, CameraPreset::kTop, CameraPreset::kChase})
    EXPECT_EQ(parse_camera(to_string(c)), c);
  EXPECT_FALSE(parse_camera("front").has_value());
  EXPECT_FALSE(parse_camera("").has_value());
  EXPECT_FALSE(parse_camera("ISO").has_value());
}

TEST(Scene, RendersWithDisplayUnsetAtTheRequestedSize) {
  ::unsetenv("DISPLAY");
  SceneRenderer r(SceneSetup{}, 320, 240);
  const Image img = r.render(golden_frame(), CameraPreset::kIso);
  const Image png = decode_png(encode_png(img));
  ASSERT_EQ(png.width, 320);
  ASSERT_EQ(png.height, 240);
  EXPECT_EQ(png.rgba, img.rgba);
  std::set<std::uint32_t> colours;
  long opaque = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) {
      const Rgba c = png.at(x, y);
      colours.insert(c.r << 16 | c.g << 8 | c.b);
      opaque += c.a == 255;
    }
  EXPECT_GT(colours.size(), 1000u) << "a blank or flat picture";
  EXPECT_EQ(opaque, 320L * 240L);
  const Blob vehicle = find_blob(png, is_vehicle_colour);
  EXPECT_GT(vehicle.count, 320 * 240 / 200) << "too few foam/nose pixels: vehicle missing?";
}

TEST(Scene, ProjectPutsTheVehicleAtTheCentreAndRejectsPointsBehind) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  const SceneFrame f = golden_frame();
  for (auto cam :
       {CameraPreset::kIso, CameraPreset::kSide, CameraPreset::kTop, CameraPreset::kChase}) {
    const auto c = r.project(f, cam, f.p_N_m);
    ASSERT_TRUE(c.has_value()) << to_string(cam);
    EXPECT_NEAR(c->x(), 160.0, 1e-9) << to_string(cam);
    EXPECT_NEAR(c->y(), 120.0, 1e-9) << to_string(cam);
  }
  // The side camera is at +E of the vehicle looking along -E: a point further out at +E is
  // behind it. Above the vehicle is up on the screen, north is to the right.
  EXPECT_FALSE(r.project(f, CameraPreset::kSide, f.p_N_m + Eigen::Vector3d(0, 20, 0)));
  EXPECT_LT(r.project(f, CameraPreset::kSide, f.p_N_m + Eigen::Vector3d(0, 0, -0.3))->y(), 120);
  EXPECT_GT(r.project(f, CameraPreset::kSide, f.p_N_m + Eigen::Vector3d(0.3, 0, 0))->x(), 160);
  // Top view: north up, east to the right.
  EXPECT_LT(r.project(f, CameraPreset::kTop, f.p_N_m + Eigen::Vector3d(0.3, 0, 0))->y(), 120);
  EXPECT_GT(r.project(f, CameraPreset::kTop, f.p_N_m + Eigen::Vector3d(0, 0.3, 0))->x(), 160);
}

TEST(Scene, VehiclePixelsLieWhereProjectSays) {
  SceneSetup setup;
  setup.mesh_path = write_probe_mesh(scratch_dir());
  SceneRenderer r(setup, 320, 240);
  struct Pose {
    Eigen::Vector3d p_N_m;
    Eigen::Quaterniond q_NB;
  };
  const Pose poses[] = {{{0.0, 0.0, 0.0}, euler_deg(0, 0, 0)},
                        {{3.0, -2.0, 1.5}, euler_deg(20, -15, 70)}};
  for (auto cam :
       {CameraPreset::kIso, CameraPreset::kSide, CameraPreset::kTop, CameraPreset::kChase}) {
    Eigen::Vector2d centroids[2];
    for (int k = 0; k < 2; ++k) {
      SceneFrame f;
      f.p_N_m = poses[k].p_N_m;
      f.q_NB = poses[k].q_NB;
      const Eigen::Vector3d probe_N = f.p_N_m + f.q_NB * kProbeCentre_B_m;
      const auto expected = r.project(f, cam, probe_N);
      ASSERT_TRUE(expected.has_value());
      const Image img = r.render(f, cam);
      const Blob blob = find_blob(img, is_probe_magenta);
      ASSERT_GT(blob.count, 40) << to_string(cam) << " pose " << k;
      EXPECT_LT((blob.centroid_px - *expected).norm(), 2.0)
          << to_string(cam) << " pose " << k << ": blob at " << blob.centroid_px.transpose()
          << ", project() says " << expected->transpose();
      EXPECT_TRUE(any_near(img, *expected, 2, is_probe_magenta)) << to_string(cam);
      centroids[k] = blob.centroid_px;
    }
    // The second pose turns the probe elsewhere on the screen.
    EXPECT_GT((centroids[1] - centroids[0]).norm(), 10.0) << to_string(cam);
  }
}

TEST(Scene, AuvNoseIsAtPlusXOfTheBody) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  // The orange nose ring sits on the hull axis ahead of the centre; from above it follows
  // the yaw, and in the side view it rises with the pitch.
  const Eigen::Vector3d nose_B_m(0.18, 0.0, -0.035);
  struct Case {
    CameraPreset cam;
    Eigen::Quaterniond q_NB;
  };
  const Case cases[] = {{CameraPreset::kTop, euler_deg(0, 0, 0)},
                        {CameraPreset::kTop, euler_deg(0, 0, 90)},
                        {CameraPreset::kTop, euler_deg(0, 0, -135)},
                        {CameraPreset::kSide, euler_deg(0, 30, 0)}};
  for (const Case& c : cases) {
    SceneFrame f;
    f.q_NB = c.q_NB;
    const auto expected = r.project(f, c.cam, f.p_N_m + f.q_NB * nose_B_m);
    const Image img = r.render(f, c.cam);
    const Blob nose = find_blob(img, is_nose_orange);
    ASSERT_GT(nose.count, 10) << to_string(c.cam);
    EXPECT_LT((nose.centroid_px - *expected).norm(), 8.0)
        << to_string(c.cam) << ": nose at " << nose.centroid_px.transpose() << ", expected "
        << expected->transpose();
  }
}

TEST(Scene, OverlaysLieWhereProjectSays) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  SceneFrame f;
  // Trail and contact beside the vehicle in both views, where nothing else is drawn: the iso
  // camera's screen-right is towards +N -E, the top view has N up and E to the right.
  for (int i = 0; i <= 10; ++i) f.trail_N_m.push_back(Eigen::Vector3d(0.8 - 0.04 * i, -0.46, 0.0));
  const Eigen::Vector3d trail_newest_N(0.42, -0.46, 0.0);  // middle of the newest segment
  const Eigen::Vector3d contact_N(-0.39, 0.46, 0.1);
  f.contacts_N_m.push_back(contact_N);
  for (auto cam : {CameraPreset::kIso, CameraPreset::kTop}) {
    const Image img = r.render(f, cam);
    const auto trail_px = r.project(f, cam, trail_newest_N);
    ASSERT_TRUE(trail_px.has_value());
    EXPECT_TRUE(any_near(img, *trail_px, 1, is_trail)) << to_string(cam);
    const auto contact_px = r.project(f, cam, contact_N);
    ASSERT_TRUE(contact_px.has_value());
    const Rgba core = img.at(int(contact_px->x()), int(contact_px->y()));
    EXPECT_GT(std::min({core.r, core.g, core.b}), 230) << to_string(cam) << ": core not white";
    const Blob ring =
        find_blob(img, is_marker_red, int(contact_px->x()) - 20, int(contact_px->y()) - 20,
                  int(contact_px->x()) + 20, int(contact_px->y()) + 20);
    ASSERT_GT(ring.count, 10) << to_string(cam);
    EXPECT_LT((ring.centroid_px - *contact_px).norm(), 1.0) << to_string(cam);
  }
}

TEST(Scene, DifferentAttitudesGiveDifferentPictures) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  SceneFrame a, b;
  b.q_NB = euler_deg(35, 0, 0);
  for (auto cam : {CameraPreset::kIso, CameraPreset::kChase}) {
    const Image ia = r.render(a, cam), ib = r.render(b, cam);
    // The window around the vehicle (which the camera centres).
    long differ = 0, total = 0;
    for (int y = 60; y < 180; ++y)
      for (int x = 100; x < 220; ++x, ++total) {
        const Rgba p = ia.at(x, y), q = ib.at(x, y);
        differ += std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)}) > 24;
      }
    EXPECT_GT(double(differ) / total, 0.15) << to_string(cam);
  }
}

TEST(Scene, GhostShowsOnlyTheAttitudeError) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  SceneFrame plain;
  plain.q_NB = euler_deg(5, 10, 20);
  SceneFrame same = plain, off = plain;
  same.q_NB_desired = plain.q_NB;
  off.q_NB_desired = euler_deg(5, 10, 50);
  const Image i_plain = r.render(plain, CameraPreset::kIso);
  // Zero error: the ghost coincides with the vehicle and the polygon offset hides it entirely.
  EXPECT_EQ(r.render(same, CameraPreset::kIso).rgba, i_plain.rgba);
  const ImageDiff d = compare_images(r.render(off, CameraPreset::kIso), i_plain, 8);
  EXPECT_GT(d.share_over_tolerance, 0.01) << "a 30 deg yaw error should show a ghost";
}

TEST(Scene, SameInputRendersBitIdentically) {
  const SceneFrame f = golden_frame();
  SceneRenderer r1(SceneSetup{}, 200, 150);
  const Image first = r1.render(f, CameraPreset::kChase);
  EXPECT_EQ(r1.render(f, CameraPreset::kChase).rgba, first.rgba);
  // A second renderer in the same thread, used in between, changes nothing.
  SceneRenderer r2(SceneSetup{}, 200, 150);
  EXPECT_EQ(r2.render(f, CameraPreset::kChase).rgba, first.rgba);
  EXPECT_EQ(r1.render(f, CameraPreset::kChase).rgba, first.rgba);
  // Moving the renderer moves its context.
  SceneRenderer moved(std::move(r1));
  EXPECT_EQ(moved.render(f, CameraPreset::kChase).rgba, first.rgba);
}

TEST(Scene, TwoThreadsRenderWhatOneDoes) {
  const SceneFrame f = golden_frame();
  Image ref_iso, ref_side;
  {
    SceneRenderer r(SceneSetup{}, 240, 180);
    ref_iso = r.render(f, CameraPreset::kIso);
    ref_side = r.render(f, CameraPreset::kSide);
  }
  Image got[2][3];
  auto work = [&](int k) {
    SceneRenderer r(SceneSetup{}, 240, 180);
    for (int i = 0; i < 3; ++i)
      got[k][i] = r.render(f, (k + i) % 2 ? CameraPreset::kSide : CameraPreset::kIso);
  };
  std::thread t0(work, 0), t1(work, 1);
  t0.join();
  t1.join();
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(got[k][i].rgba, ((k + i) % 2 ? ref_side : ref_iso).rgba) << k << ", " << i;
}

TEST(Scene, MatchesGoldenImage) {
  SceneRenderer r(SceneSetup{}, 320, 240);
  const Image img = r.render(golden_frame(), CameraPreset::kIso);
  if (const char* update = std::getenv("AUVTUNE_UPDATE_GOLDEN"); update && update[0] == '1') {
    std::filesystem::create_directories(kGolden.parent_path());
    write_png(kGolden, img, 9);
    GTEST_SKIP() << "rewrote " << kGolden;
  }
  ASSERT_TRUE(std::filesystem::exists(kGolden)) << kGolden << " is missing";
  const Image golden = read_png(kGolden);
  ASSERT_EQ(golden.width, img.width);
  ASSERT_EQ(golden.height, img.height);
  const ImageDiff d = compare_images(img, golden, 24);
  if (d.mean_abs >= 2.0 || d.share_over_tolerance >= 0.01) write_png("scene_iso.actual.png", img);
  // Loose enough for another CPU's llvmpipe rounding, tight enough for a moved object.
  EXPECT_LT(d.mean_abs, 2.0);
  EXPECT_LT(d.share_over_tolerance, 0.01);
}

TEST(Scene, RejectsSizesOutsideTheRange) {
  try {
    SceneRenderer r(SceneSetup{}, 5000, 100);
    FAIL() << "5000 px wide was accepted";
  } catch (const RenderError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("width"), std::string::npos) << msg;
    EXPECT_NE(msg.find("5000"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1..4096"), std::string::npos) << msg;
  }
  try {
    SceneRenderer r(SceneSetup{}, 100, 0);
    FAIL() << "0 px high was accepted";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("height 0"), std::string::npos) << e.what();
  }
}

TEST(Scene, MissingMeshNamesTheFile) {
  SceneSetup setup;
  setup.mesh_path = scratch_dir() / "no_such_auv.obj";
  try {
    SceneRenderer r(setup, 64, 64);
    FAIL() << "a missing mesh was accepted";
  } catch (const ObjError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_auv.obj"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 0);
  }
}

TEST(Scene, MalformedObjNamesFileAndLine) {
  const auto dir = scratch_dir();
  write_text(dir / "ok.mtl", "newmtl red\nKd 1 0 0\n");
  struct Case {
    const char* text;
    int line;
    const char* says;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 0\nv 0 banana 0\nf 1 2 3\n", 3, "'banana' is not a number"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "at least 3 corners"},
      {"mtllib ok.mtl\nusemtl blue\n", 2, "material 'blue'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n", 5, "normal index 2"},
      {"v 0 0 0\ncurv 0 1 1 2\n", 2, "unsupported statement 'curv'"},
  };
  for (const Case& c : cases) {
    const auto path = dir / "bad.obj";
    write_text(path, c.text);
    SceneSetup setup;
    setup.mesh_path = path;
    try {
      SceneRenderer r(setup, 64, 64);
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ObjError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.line(), c.line) << msg;
      EXPECT_NE(msg.find("bad.obj:" + std::to_string(c.line) + ":"), std::string::npos) << msg;
      EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
    }
  }
  // A bad line in the material library names that file.
  write_text(dir / "bad.mtl", "newmtl red\nKd 1 0\n");
  write_text(dir / "uses_bad.obj", "mtllib bad.mtl\n");
  try {
    load_obj(dir / "uses_bad.obj");
    ADD_FAILURE() << "a bad Kd was accepted";
  } catch (const ObjError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mtl:2:"), std::string::npos) << e.what();
  }
}

TEST(SceneMesh, AuvAssetHasItsPartsAndFitsTheCollisionBox) {
  TriangleMesh mesh = load_obj(default_mesh_path());
  std::set<std::string> materials;
  for (const auto& p : mesh.parts) materials.insert(p.material);
  for (const char* m : {"frame", "hull", "nose", "dome", "foam", "duct", "propeller"})
    EXPECT_TRUE(materials.count(m)) << "no part made of " << m;
  int thruster_ducts = 0;
  for (const auto& p : mesh.parts)
    thruster_ducts += p.name.starts_with("thruster_") && p.name.ends_with("_duct");
  EXPECT_EQ(thruster_ducts, 6) << "four horizontal and two vertical thrusters (Table 1)";
  const engine::VehicleConfig vehicle;
  Eigen::Vector3d reach = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) reach[k] = std::max(reach[k], std::abs(double(v.p_B_m[k])));
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(reach[k], vehicle.size_m[k] / 2 + 1e-6) << "axis " << k;
    EXPECT_GT(reach[k], 0.9 * vehicle.size_m[k] / 2) << "axis " << k;
  }
  fit_mesh_to_box(mesh, vehicle.size_m);
  reach.setZero();
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) reach[k] = std::max(reach[k], std::abs(double(v.p_B_m[k])));
  EXPECT_TRUE(reach.isApprox(vehicle.size_m / 2, 1e-6)) << reach.transpose();
  // Every normal stays unit and faces out of its triangle's side (counter-clockwise outside).
  int disagree = 0;
  for (std::size_t i = 0; i < mesh.vertices.size(); i += 3) {
    Eigen::Vector3f a(mesh.vertices[i].p_B_m.data()), b(mesh.vertices[i + 1].p_B_m.data()),
        c(mesh.vertices[i + 2].p_B_m.data());
    const Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() < 1e-10f) continue;
    Eigen::Vector3f vn = Eigen::Vector3f(mesh.vertices[i].n_B.data()) +
                         Eigen::Vector3f(mesh.vertices[i + 1].n_B.data()) +
                         Eigen::Vector3f(mesh.vertices[i + 2].n_B.data());
    disagree += n.dot(vn) <= 0.0f;
  }
  EXPECT_EQ(disagree, 0) << "triangles wound against their normals";
}

TEST(SceneMesh, TankFacesLookIntoTheTank) {
  engine::TankConfig tank;
  tank.center_m = Eigen::Vector3d(1.0, -2.0, 3.0);
  const TankSurfaces s = tank_surfaces(tank);
  EXPECT_EQ(s.floor_count, 6);
  EXPECT_EQ(s.walls_count, 24);
  EXPECT_EQ(s.water_count, 6);
  for (std::size_t i = 0; i < s.vertices.size(); i += 3) {
    const Eigen::Vector3f a(s.vertices[i].p_N_m.data()), b(s.vertices[i + 1].p_N_m.data()),
        c(s.vertices[i + 2].p_N_m.data());
    const Eigen::Vector3f n(s.vertices[i].n_N.data());
    EXPECT_GT((b - a).cross(c - a).dot(n), 0.0f) << "triangle " << i / 3 << " wound outwards";
    const Eigen::Vector3f to_centre = tank.center_m.cast<float>() - a;
    EXPECT_GT(to_centre.dot(n), 0.0f) << "triangle " << i / 3 << " faces out of the tank";
  }
  // The floor is the bottom (largest D), the water surface the top.
  EXPECT_FLOAT_EQ(s.vertices[s.floor_first].p_N_m[2], 3.0f + 5.0f);
  EXPECT_FLOAT_EQ(s.vertices[s.water_first].p_N_m[2], 3.0f - 5.0f);
}

}  // namespace
}  // namespace auvtune::render
