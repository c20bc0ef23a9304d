// A small Wavefront OBJ (+ MTL) reader for the vehicle mesh: triangles with normals and one
// colour per material. It reads the subset scripts/make_auv_mesh.py writes (v, vn, f, o, g,
// usemtl, mtllib; vt and s are accepted and ignored) and rejects everything else with the file
// and line, so a typo in the asset fails loudly instead of drawing a wrong vehicle.
#pragma once

#include <array>
#include <filesystem>
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "render_error.hpp"

namespace auvtune::render {

using Rgb = std::array<float, 3>;  // 0..1 per channel

// Plain floats: the layout is uploaded to GL as is (position, normal, colour).
struct MeshVertex {
  std::array<float, 3> p_B_m;  // body frame: x forward, y starboard, z down
  std::array<float, 3> n_B;    // unit
  Rgb rgb;
};

struct MeshPart {
  std::string name;      // OBJ `o` / `g`
  std::string material;  // OBJ `usemtl`
  int first_vertex = 0;
  int vertex_count = 0;
};

struct TriangleMesh {
  std::vector<MeshVertex> vertices;  // three per triangle, counter-clockwise seen from outside
  std::vector<MeshPart> parts;
};

// An OBJ or MTL file that cannot be read. line() is 1-based; 0 when the file does not open.
class ObjError : public RenderError {
 public:
  ObjError(std::filesystem::path path, int line, const std::string& message);
  const std::filesystem::path& path() const { return path_; }
  int line() const { return line_; }

 private:
  std::filesystem::path path_;
  int line_;
};

using MaterialTable = std::map<std::string, Rgb>;  // name -> Kd

// Reads `newmtl` and `Kd`; other MTL statements (Ka, Ks, Ns, d, illum, map_*) are skipped.
MaterialTable parse_mtl(std::istream& in, const std::filesystem::path& name_for_errors);
MaterialTable load_mtl(const std::filesystem::path& path);

// `mtllib` names are resolved against `base_dir`. Faces with more than three corners are split
// into fans (the asset only has convex faces); faces without normals get the flat normal.
// Parts without a material are drawn in kDefaultRgb.
inline constexpr Rgb kDefaultRgb{0.7f, 0.7f, 0.7f};
TriangleMesh parse_obj(std::istream& in, const std::filesystem::path& name_for_errors,
                       const std::filesystem::path& base_dir);
TriangleMesh load_obj(const std::filesystem::path& path);

}  // namespace auvtune::render
