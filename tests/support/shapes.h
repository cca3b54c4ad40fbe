// Small meshes with known counts and measures, generated for the unit tests.
#pragma once

#include "tempomesh/core/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace tempomesh::test {

/// Axis-aligned cube [0,s]^3: 8 vertices, 12 outward triangles, closed.
/// With `uvs`, a cross-shaped atlas: 14 UVs, 6 faces' seams.
inline Mesh cube(double s = 1.0, bool uvs = false) {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.emplace_back(s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1));
  // Quads (outward, counter-clockwise): -x, +x, -y, +y, -z, +z
  const int q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& f : q) {
    m.faces.push_back({static_cast<std::uint32_t>(f[0]), static_cast<std::uint32_t>(f[1]),
                       static_cast<std::uint32_t>(f[2])});
    m.faces.push_back({static_cast<std::uint32_t>(f[0]), static_cast<std::uint32_t>(f[2]),
                       static_cast<std::uint32_t>(f[3])});
  }
  if (uvs) {
    // Each quad its own chart: 4 UVs per face, 24 UVs, 6 charts.
    for (int f = 0; f < 6; ++f) {
      const double u0 = 0.25 * (f % 4), v0 = 0.5 * (f / 4);
      m.uvs.emplace_back(u0, v0);
      m.uvs.emplace_back(u0 + 0.2, v0);
      m.uvs.emplace_back(u0 + 0.2, v0 + 0.4);
      m.uvs.emplace_back(u0, v0 + 0.4);
      const auto b = static_cast<std::uint32_t>(4 * f);
      m.uv_faces.push_back({b, b + 1, b + 2});
      m.uv_faces.push_back({b, b + 2, b + 3});
    }
  }
  return m;
}

/// Icosphere of radius r after `levels` subdivisions: 10*4^k + 2 vertices, 20*4^k faces.
inline Mesh icosphere(int levels, double r = 1.0) {
  Mesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double v[12][3] = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                           {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& p : v) m.positions.push_back(Vec3(p[0], p[1], p[2]).normalized());
  const std::uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                  {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                  {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                  {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (const auto& t3 : f) m.faces.push_back({t3[0], t3[1], t3[2]});
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const auto i = static_cast<std::uint32_t>(m.positions.size());
      m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      mid.emplace(key, i);
      return i;
    };
    std::vector<Tri> next;
    for (const Tri& t3 : m.faces) {
      const std::uint32_t a = midpoint(t3[0], t3[1]), b = midpoint(t3[1], t3[2]), c = midpoint(t3[2], t3[0]);
      next.push_back({t3[0], a, c});
      next.push_back({t3[1], b, a});
      next.push_back({t3[2], c, b});
      next.push_back({a, b, c});
    }
    m.faces = std::move(next);
  }
  for (Vec3& p : m.positions) p *= r;
  return m;
}

/// n x n grid of quads in the z = 0 plane over [0,1]^2, with per-vertex UVs = (x, y).
inline Mesh grid(int n) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      m.positions.emplace_back(static_cast<double>(i) / n, static_cast<double>(j) / n, 0.0);
      m.uvs.emplace_back(static_cast<double>(i) / n, static_cast<double>(j) / n);
    }
  auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  m.uv_faces = m.faces;
  return m;
}

/// A torus (genus 1) of n x n quads, radii 1 and `tube`, in two triangles each.
inline Mesh torus(int n, double tube = 0.3) {
  Mesh m;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / n;
      m.positions.push_back({(1 + tube * std::cos(v)) * std::cos(u), (1 + tube * std::cos(v)) * std::sin(u),
                             tube * std::sin(v)});
    }
  auto at = [n](int i, int j) { return static_cast<std::uint32_t>(((i + n) % n) * n + (j + n) % n); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      m.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

/// A closed box [0, sx] x [0, sy] x [0, sz] whose sides are grids of squares
/// of side `step` (two triangles each), welded along the box's edges.
inline Mesh box(double sx, double sy, double sz, double step) {
  const int n[3] = {std::max(1, static_cast<int>(std::lround(sx / step))),
                    std::max(1, static_cast<int>(std::lround(sy / step))),
                    std::max(1, static_cast<int>(std::lround(sz / step)))};
  const double size[3] = {sx, sy, sz};
  Mesh m;
  std::map<std::array<long, 3>, std::uint32_t> index;  // lattice coordinates -> vertex
  auto vertex = [&](std::array<long, 3> c) {
    const auto [it, inserted] = index.emplace(c, static_cast<std::uint32_t>(m.positions.size()));
    if (inserted) {
      m.positions.emplace_back(size[0] * static_cast<double>(c[0]) / n[0],
                               size[1] * static_cast<double>(c[1]) / n[1],
                               size[2] * static_cast<double>(c[2]) / n[2]);
    }
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < n[u]; ++i)
        for (int j = 0; j < n[v]; ++j) {
          std::array<std::uint32_t, 4> q;
          for (int c = 0; c < 4; ++c) {
            std::array<long, 3> l;
            l[axis] = side ? n[axis] : 0;
            l[u] = i + (c == 1 || c == 2);
            l[v] = j + (c >= 2);
            q[c] = vertex(l);
          }
          // (u, v, axis) is right-handed: counter-clockwise seen from outside on the far side.
          if (side)
            m.faces.push_back({q[0], q[1], q[2]}), m.faces.push_back({q[0], q[2], q[3]});
          else
            m.faces.push_back({q[0], q[2], q[1]}), m.faces.push_back({q[0], q[3], q[2]});
        }
  }
  return m;
}

/// The bytes of a file (empty when it cannot be read).
inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// The contents of a file as text (empty when it cannot be read).
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Every name in `dir`, hidden ones too, sorted.
inline std::vector<std::string> listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("tempomesh_test_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  /// Writes `text` (or bytes) to a file in the folder and returns its path.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const auto p = path_ / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  std::filesystem::path path_;
};

/// The test process's own folder, made at its first use under the system temp dir and removed
/// at exit: a test writes its inputs and outputs there (`test_path`), so that nothing it
/// writes or compares depends on where the checkout, the build tree or TMPDIR lie (ctest runs
/// every test in a process of its own, in the build tree: a stream written straight into TMPDIR
/// named a texture beside the build tree by a path that changed with their places).
inline const TempDir& process_dir() {
  static const TempDir dir;
  return dir;
}

/// `name` in the test process's own folder (`process_dir`).
inline std::filesystem::path test_path(const std::string& name) { return process_dir() / name; }

/// Distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
/// Directions and lengths of `starfish`'s spikes.
inline const Vec3 kSpike[4] = {Vec3(1, 1, 1).normalized(), Vec3(1, -1, -1).normalized(),
                               Vec3(-1, 1, -1).normalized(), Vec3(-1, -1, 1).normalized()};
inline const double kSpikeLength[4] = {2.0, 1.6, 1.3, 1.0};

/// A unit sphere (icosphere of `levels`) with four spikes of different lengths
/// along the tetrahedron's directions: limb-like extremities and no symmetry.
inline Mesh starfish(int levels = 3) {
  Mesh m = icosphere(levels, 1.0);
  for (Vec3& p : m.positions) {
    double r = 1.0;
    for (int i = 0; i < 4; ++i) {
      const double c = (p.dot(kSpike[i]) - 0.8) / 0.2;
      if (c > 0) r += kSpikeLength[i] * c * c;
    }
    p *= r;
  }
  return m;
}

inline double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

/// Brute-force distance from p to the surface of `mesh`.
inline double point_mesh_distance(const Vec3& p, const Mesh& mesh) {
  double best = 1e300;
  for (const Tri& t : mesh.faces) {
    best = std::min(
        best, point_triangle_distance(p, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]));
  }
  return best;
}

}  // namespace tempomesh::test
