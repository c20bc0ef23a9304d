#include "obj_mesh.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <string_view>

namespace auvtune::render {

ObjError::ObjError(std::filesystem::path path, int line, const std::string& message)
    : RenderError(line > 0 ? path.string() + ":" + std::to_string(line) + ": " + message
                           : path.string() + ": " + message),
      path_(std::move(path)),
      line_(line) {}

namespace {

// Splits a statement into whitespace-separated words; a '#' starts a comment.
std::vector<std::string_view> words(std::string_view line) {
  if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

// from_chars, not strtod: locale-independent and strict about trailing garbage.
std::optional<double> to_double(std::string_view s) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<long> to_long(std::string_view s) {
  long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// Reads `count` numbers after the keyword, allowing `optional_extra` more (the w of `v`).
std::array<float, 3> three_numbers(const std::vector<std::string_view>& w, int optional_extra,
                                   const std::filesystem::path& path, int line) {
  const int n = static_cast<int>(w.size()) - 1;
  if (n < 3 || n > 3 + optional_extra)
    throw ObjError(path, line,
                   "'" + std::string(w[0]) + "' needs 3 numbers, got " + std::to_string(n));
  std::array<float, 3> out{};
  for (int k = 0; k < 3; ++k) {
    const auto v = to_double(w[k + 1]);
    if (!v) throw ObjError(path, line, "'" + std::string(w[k + 1]) + "' is not a number");
    out[k] = static_cast<float>(*v);
  }
  return out;
}

// OBJ indices are 1-based; negative ones count back from the last element defined so far.
int resolve_index(std::string_view s, std::size_t defined, const char* what,
                  const std::filesystem::path& path, int line) {
  const auto i = to_long(s);
  if (!i || *i == 0)
    throw ObjError(path, line, std::string("bad ") + what + " index '" + std::string(s) + "'");
  const long resolved = *i > 0 ? *i - 1 : static_cast<long>(defined) + *i;
  if (resolved < 0 || resolved >= static_cast<long>(defined))
    throw ObjError(path, line,
                   std::string(what) + " index " + std::to_string(*i) + " is out of range (" +
                       std::to_string(defined) + " defined so far)");
  return static_cast<int>(resolved);
}

std::array<float, 3> normalized(const std::array<float, 3>& a) {
  const float n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (!(n > 0.0f)) return {0.0f, 0.0f, 1.0f};
  return {a[0] / n, a[1] / n, a[2] / n};
}

std::array<float, 3> flat_normal(const std::array<float, 3>& a, const std::array<float, 3>& b,
                                 const std::array<float, 3>& c) {
  const std::array<float, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const std::array<float, 3> v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return normalized(
      {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]});
}

// Calls statement(words, line) for every non-empty line; lines count from 1.
template <class Fn>
void for_each_statement(std::istream& in, Fn statement) {
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (const auto w = words(text); !w.empty()) statement(w, line);
  }
}

std::ifstream open_or_throw(const std::filesystem::path& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw ObjError(path, 0, std::string("cannot open ") + what + " file");
  return in;
}

}  // namespace

MaterialTable parse_mtl(std::istream& in, const std::filesystem::path& path) {
  MaterialTable table;
  std::string current;
  for_each_statement(in, [&](const std::vector<std::string_view>& w, int line) {
    if (w[0] == "newmtl") {
      if (w.size() != 2) throw ObjError(path, line, "'newmtl' needs one name");
      current = std::string(w[1]);
      table[current] = kDefaultRgb;
    } else if (w[0] == "Kd") {
      if (current.empty()) throw ObjError(path, line, "'Kd' before any 'newmtl'");
      const auto kd = three_numbers(w, 0, path, line);
      for (float c : kd)
        if (c < 0.0f || c > 1.0f) throw ObjError(path, line, "Kd components must be in 0..1");
      table[current] = kd;
    }
  });
  return table;
}

MaterialTable load_mtl(const std::filesystem::path& path) {
  auto in = open_or_throw(path, "material");
  return parse_mtl(in, path);
}

TriangleMesh parse_obj(std::istream& in, const std::filesystem::path& path,
                       const std::filesystem::path& base_dir) {
  TriangleMesh mesh;
  std::vector<std::array<float, 3>> positions, normals;
  MaterialTable materials;
  std::string object_name = "default";
  std::string material_name;
  Rgb rgb = kDefaultRgb;

  // A part is a run of faces with one object name and one material.
  auto start_part = [&] {
    if (!mesh.parts.empty() && mesh.parts.back().vertex_count == 0) mesh.parts.pop_back();
    mesh.parts.push_back({object_name, material_name, static_cast<int>(mesh.vertices.size()), 0});
  };
  start_part();

  for_each_statement(in, [&](const std::vector<std::string_view>& w, int line) {
    const std::string_view key = w[0];
    if (key == "v") {
      positions.push_back(three_numbers(w, 1, path, line));
    } else if (key == "vn") {
      normals.push_back(normalized(three_numbers(w, 0, path, line)));
    } else if (key == "vt" || key == "s") {
      // Texture coordinates and smoothing groups: nothing here uses them.
    } else if (key == "o" || key == "g") {
      object_name = w.size() > 1 ? std::string(w[1]) : "default";
      start_part();
    } else if (key == "mtllib") {
      if (w.size() != 2) throw ObjError(path, line, "'mtllib' needs one file name");
      const auto table = load_mtl(base_dir / std::string(w[1]));
      materials.insert(table.begin(), table.end());
    } else if (key == "usemtl") {
      if (w.size() != 2) throw ObjError(path, line, "'usemtl' needs one name");
      material_name = std::string(w[1]);
      const auto it = materials.find(material_name);
      if (it == materials.end())
        throw ObjError(path, line, "material '" + material_name + "' is not in any mtllib");
      rgb = it->second;
      start_part();
    } else if (key == "f") {
      if (w.size() < 4)
        throw ObjError(path, line,
                       "a face needs at least 3 corners, got " + std::to_string(w.size() - 1));
      struct Corner {
        int v;
        int n;  // -1: no normal given
      };
      std::vector<Corner> corners;
      for (std::size_t k = 1; k < w.size(); ++k) {
        // v, v/vt, v//vn or v/vt/vn.
        const std::string_view c = w[k];
        const auto s1 = c.find('/');
        Corner corner{resolve_index(c.substr(0, s1), positions.size(), "vertex", path, line), -1};
        if (s1 != std::string_view::npos) {
          const auto s2 = c.find('/', s1 + 1);
          if (s2 != std::string_view::npos && s2 + 1 < c.size())
            corner.n = resolve_index(c.substr(s2 + 1), normals.size(), "normal", path, line);
          else if (s2 != std::string_view::npos)
            throw ObjError(path, line, "corner '" + std::string(c) + "' ends with '/'");
        }
        corners.push_back(corner);
      }
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        const Corner tri[3] = {corners[0], corners[k], corners[k + 1]};
        const auto n_flat =
            flat_normal(positions[tri[0].v], positions[tri[1].v], positions[tri[2].v]);
        for (const Corner& c : tri)
          mesh.vertices.push_back({positions[c.v], c.n >= 0 ? normals[c.n] : n_flat, rgb});
        mesh.parts.back().vertex_count += 3;
      }
    } else {
      throw ObjError(path, line, "unsupported statement '" + std::string(key) + "'");
    }
  });
  if (mesh.parts.back().vertex_count == 0) mesh.parts.pop_back();
  if (mesh.vertices.empty()) throw ObjError(path, 0, "the mesh has no faces");
  return mesh;
}

TriangleMesh load_obj(const std::filesystem::path& path) {
  auto in = open_or_throw(path, "mesh");
  return parse_obj(in, path, path.parent_path());
}

}  // namespace auvtune::render
