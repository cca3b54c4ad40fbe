#include "tempomesh/sample/sample.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/image.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/io.h"
#include "tempomesh/remesh/remesh.h"
#include "tempomesh/spatial/bvh.h"

#include <fmt/format.h>
#include <stb_image_write.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <thread>
#include <unordered_map>

namespace tempomesh {
namespace {

using Affine = Eigen::Isometry3d;
constexpr double kPi = std::numbers::pi;

struct Bone {
  int parent;
  Vec3 pivot;  // rest-space joint position
};

struct Capsule {
  Vec3 a, b;
  double radius;
  int bone;
  int chart;  // atlas tile
};

/// The arms hang away from the body at rest (an A pose, as a performer stands for a capture),
/// turned about the shoulder by this angle (radians): the slot between forearm and hip is then
/// deeper than the polygonizer's grid (75 mm wide), so no frame bridges it where another does
/// not (a bridge in one frame's triangulation and not in the next left true positions 40 mm off
/// the next frame's surface).
constexpr double kArmRestAbduction = 0.17;

/// Rest point `p` of an arm of side `side` (+1 left, -1 right) turned outward about its shoulder.
Vec3 abducted(const Vec3& p, double side) {
  const Vec3 shoulder(side * 200, 1370, 0);
  return shoulder + Eigen::AngleAxisd(side * kArmRestAbduction, Vec3::UnitZ()) * (p - shoulder);
}

// Bones: 0 root, 1 torso, 2 head, 3/4 left upper/lower arm, 5/6 right arm,
// 7/8 left thigh/shin, 9/10 right leg.
const std::array<Bone, 11> kBones = {{
    {-1, {0, 0, 0}},
    {0, {0, 950, 0}},
    {1, {0, 1450, 0}},
    {1, {200, 1370, 0}},
    {3, abducted({246, 1112, 0}, 1)},
    {1, {-200, 1370, 0}},
    {5, abducted({-246, 1112, 0}, -1)},
    {0, {95, 950, 0}},
    {7, {100, 520, 0}},
    {0, {-95, 950, 0}},
    {9, {-100, 520, 0}},
}};

std::vector<Capsule> make_capsules() {
  std::vector<Capsule> c = {
      {{0, 1000, 0}, {0, 1320, 0}, 150, 1, 0},       // torso
      {{-60, 1260, 10}, {60, 1260, 10}, 120, 1, 1},  // chest
      {{-85, 950, 0}, {85, 950, 0}, 115, 0, 2},      // hips
      {{0, 1390, 0}, {0, 1480, 0}, 52, 2, 3},        // neck
      {{0, 1585, 10}, {0, 1600, 15}, 105, 2, 4},     // head
      {{0, 1570, 100}, {0, 1560, 112}, 22, 2, 4},    // nose
  };
  for (int side : {1, -1}) {
    const double s = side;
    const int arm = side > 0 ? 3 : 5;
    const int leg = side > 0 ? 7 : 9;
    const int tile = side > 0 ? 5 : 10;
    auto arm_capsule = [&](const Vec3& a, const Vec3& b, double r, int bone, int chart) {
      c.push_back({abducted(a, s), abducted(b, s), r, bone, chart});
    };
    arm_capsule({s * 200, 1360, 0}, {s * 245, 1120, 0}, 48, arm, tile);            // upper arm
    arm_capsule({s * 247, 1110, 0}, {s * 290, 880, 5}, 40, arm + 1, tile + 1);     // forearm
    arm_capsule({s * 298, 830, 15}, {s * 305, 790, 25}, 44, arm + 1, tile + 2);    // hand
    c.push_back({{s * 95, 930, 0}, {s * 100, 535, 0}, 72, leg, tile + 3});         // thigh
    c.push_back({{s * 100, 520, 0}, {s * 105, 110, -5}, 52, leg + 1, tile + 4});   // shin
    c.push_back({{s * 105, 60, -30}, {s * 112, 48, 140}, 42, leg + 1, tile + 4});  // foot
  }
  c.push_back({{-180, 1380, 0}, {180, 1380, 0}, 60, 1, 15});  // shoulders
  return c;
}

const std::vector<Capsule>& capsules() {
  static const std::vector<Capsule> c = make_capsules();
  return c;
}

double capsule_distance(const Vec3& q, const Capsule& c) {
  const Vec3 ab = c.b - c.a;
  const double t = std::clamp((q - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (q - (c.a + t * ab)).norm() - c.radius;
}

double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

/// Signed distance (approximately) of the rest-pose figure; negative inside.
double rest_field(const Vec3& q) {
  double d = 1e30;
  for (const Capsule& c : capsules()) d = smooth_min(d, capsule_distance(q, c), 45.0);
  return d;
}

/// Bone transforms (posed = T * rest) at time t seconds.
/// The sample sound's rate (the sound track's own, codec/stream.h's kSoundRate).
constexpr int kSampleSoundRate = 48000;

std::array<Affine, kBones.size()> pose_at(double t, double motion) {
  const double w = 2.0 * kPi * t / 2.0;  // 2 s cycle
  std::array<Eigen::Quaterniond, kBones.size()> rot;
  const Vec3 X = Vec3::UnitX(), Y = Vec3::UnitY();
  auto aa = [&](double angle, const Vec3& axis) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(motion * angle, axis));
  };
  rot[0] = aa(0.6 * std::sin(0.5 * w), Y);                   // body turning
  rot[1] = aa(0.18 * std::sin(w) + 0.1, X);                  // torso bending forward
  rot[2] = aa(0.25 * std::sin(2 * w), X);                    // head nodding
  rot[3] = aa(0.7 * std::sin(w), X);                         // left shoulder swing
  rot[4] = aa(-0.5 - 0.6 * (1 + std::sin(w + 1.0)) / 2, X);  // left elbow bend
  rot[5] = aa(-0.7 * std::sin(w), X);                        // right shoulder swing
  rot[6] = aa(-0.5 - 0.6 * (1 + std::sin(w + 1.0 + kPi)) / 2, X);
  rot[7] = aa(-0.5 * std::sin(w), X);                            // left hip swing
  rot[8] = aa(0.2 + 0.6 * std::max(0.0, std::sin(w - 0.5)), X);  // left knee
  rot[9] = aa(0.5 * std::sin(w), X);
  rot[10] = aa(0.2 + 0.6 * std::max(0.0, std::sin(w - 0.5 + kPi)), X);
  std::array<Affine, kBones.size()> T;
  for (std::size_t b = 0; b < kBones.size(); ++b) {
    Affine local = Affine::Identity();
    local.translate(kBones[b].pivot);
    local.rotate(rot[b]);
    local.translate(-kBones[b].pivot);
    if (b == 0) {
      // Sway sideways and bob as the figure steps.
      const Vec3 sway(motion * 40.0 * std::sin(w), motion * 15.0 * std::abs(std::sin(w)), 0.0);
      local.pretranslate(sway);
    }
    T[b] = kBones[b].parent < 0 ? local : T[static_cast<std::size_t>(kBones[b].parent)] * local;
  }
  return T;
}

/// Linear blend skinning of rest points: each point follows its nearby bones,
/// weighted by its distance to their capsules, so joints bend smoothly.
class Skinning {
 public:
  explicit Skinning(const std::array<Affine, kBones.size()>& T) : T_(T) {}

  [[nodiscard]] Vec3 operator()(const Vec3& q) const {
    constexpr double kSigma = 18.0;  // blend width, mm
    const auto& caps = capsules();
    std::array<double, 32> d;
    double dmin = 1e30;
    for (std::size_t i = 0; i < caps.size(); ++i) {
      d[i] = capsule_distance(q, caps[i]);
      dmin = std::min(dmin, d[i]);
    }
    std::array<double, kBones.size()> wb{};
    for (std::size_t i = 0; i < caps.size(); ++i) {
      const double x = (d[i] - dmin) / kSigma;
      if (x < 12.0) wb[static_cast<std::size_t>(caps[i].bone)] += std::exp(-x);
    }
    Vec3 p = Vec3::Zero();
    double sum = 0.0;
    for (std::size_t b = 0; b < wb.size(); ++b) {
      if (wb[b] == 0.0) continue;
      p += wb[b] * (T_[b] * q);
      sum += wb[b];
    }
    return p / sum;
  }

 private:
  std::array<Affine, kBones.size()> T_;
};

/// Marching tetrahedra (six Kuhn tetrahedra per cube, so neighbouring cubes
/// share face diagonals and the surface is closed and manifold).
/// Polygonizes the rest shape on a grid of spacing h whose origin is moved by `shift`.
Mesh polygonize(const Vec3& lo, const Vec3& hi, double h, const Vec3& shift) {
  const Vec3 origin = lo - Vec3::Constant(2 * h) + shift;
  const int nx = static_cast<int>(std::ceil((hi.x() - origin.x()) / h)) + 3;
  const int ny = static_cast<int>(std::ceil((hi.y() - origin.y()) / h)) + 3;
  const int nz = static_cast<int>(std::ceil((hi.z() - origin.z()) / h)) + 3;
  auto id = [&](int i, int j, int k) {
    return static_cast<std::int64_t>(i) +
           static_cast<std::int64_t>(nx) * (j + static_cast<std::int64_t>(ny) * k);
  };
  auto pos = [&](int i, int j, int k) { return Vec3(origin + h * Vec3(i, j, k)); };
  std::vector<double> f(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
                        static_cast<std::size_t>(nz));
  parallel_for(
      static_cast<std::size_t>(nz),
      [&](std::size_t k0, std::size_t k1) {
        for (auto k = static_cast<int>(k0); k < static_cast<int>(k1); ++k)
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
              double v = rest_field(pos(i, j, k));
              if (std::abs(v) < 1e-7 * h) v = 1e-7 * h;  // keep the surface off grid points
              f[static_cast<std::size_t>(id(i, j, k))] = v;
            }
      },
      1);
  Mesh out;
  std::unordered_map<std::int64_t, std::uint32_t> edge_vertex;
  auto edge_point = [&](std::int64_t a, const Vec3& pa, std::int64_t b, const Vec3& pb) -> std::uint32_t {
    const std::int64_t key = a * static_cast<std::int64_t>(f.size()) + b;
    const auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const double fa = f[static_cast<std::size_t>(a)], fb = f[static_cast<std::size_t>(b)];
    const double t = fa / (fa - fb);
    const Vec3 p = pa + t * (pb - pa);
    const auto v = static_cast<std::uint32_t>(out.positions.size());
    out.positions.push_back(p);
    edge_vertex.emplace(key, v);
    return v;
  };
  static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        // Skip cubes the surface cannot cross.
        bool neg = false, posv = false;
        for (int c = 0; c < 8; ++c) {
          const double v = f[static_cast<std::size_t>(id(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2)))];
          (v < 0 ? neg : posv) = true;
        }
        if (!neg || !posv) continue;
        for (const auto& perm : kPerm) {
          std::array<int, 3> g[4];
          g[0] = {i, j, k};
          for (int s = 1; s < 4; ++s) {
            g[s] = g[s - 1];
            g[s][static_cast<std::size_t>(perm[s - 1])] += 1;
          }
          std::int64_t gid[4];
          Vec3 gp[4];
          double gv[4];
          int inside = 0;
          for (int s = 0; s < 4; ++s) {
            gid[s] = id(g[s][0], g[s][1], g[s][2]);
            gp[s] = pos(g[s][0], g[s][1], g[s][2]);
            gv[s] = f[static_cast<std::size_t>(gid[s])];
            inside += gv[s] < 0;
          }
          if (inside == 0 || inside == 4) continue;
          auto ev = [&](int a, int b) {
            return gid[a] < gid[b] ? edge_point(gid[a], gp[a], gid[b], gp[b])
                                   : edge_point(gid[b], gp[b], gid[a], gp[a]);
          };
          std::vector<int> in, outv;
          for (int s = 0; s < 4; ++s) (gv[s] < 0 ? in : outv).push_back(s);
          auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, const Vec3& inside_point) {
            const Vec3& pa = out.positions[a];
            const Vec3 n = (out.positions[b] - pa).cross(out.positions[c] - pa);
            const Vec3 centre = (pa + out.positions[b] + out.positions[c]) / 3.0;
            if (n.dot(centre - inside_point) < 0) std::swap(b, c);
            out.faces.push_back({a, b, c});
          };
          if (in.size() == 1 || in.size() == 3) {
            const auto& lone = in.size() == 1 ? in : outv;
            const auto& rest = in.size() == 1 ? outv : in;
            const Vec3 ip = in.size() == 1 ? gp[in[0]] : (gp[in[0]] + gp[in[1]] + gp[in[2]]) / 3.0;
            emit(ev(lone[0], rest[0]), ev(lone[0], rest[1]), ev(lone[0], rest[2]), ip);
          } else {
            const std::uint32_t a = ev(in[0], outv[0]), b = ev(in[0], outv[1]);
            const std::uint32_t c = ev(in[1], outv[1]), d = ev(in[1], outv[0]);
            const Vec3 ip = 0.5 * (gp[in[0]] + gp[in[1]]);
            emit(a, b, c, ip);
            emit(a, c, d, ip);
          }
        }
      }
  return out;
}

/// A frame's own UV layout (SampleOptions::frame_textures): every capsule (19)
/// its own cell of a 5 x 4 atlas, placed and mirrored anew each frame. A cell
/// holds six planar charts of its capsule (3 x 2 sub-cells), one per direction
/// of the capsule's frame: a face goes to the one its rest normal faces most,
/// so that no chart folds (a capture's atlas does not; a cylinder's angle
/// around the axis would, at the capsule's ends and where capsules blend).
struct FrameLayout {
  std::array<int, 20> cell{};             // capsule -> cell (column + 5 row)
  std::array<int, 20> mirror{};           // bit 0: u mirrored, bit 1: s mirrored
  std::array<int, 20> capsule_of_cell{};  // -1: the cell no capsule has
};

FrameLayout frame_layout(std::size_t index) {
  FrameLayout l;
  l.capsule_of_cell.fill(-1);
  const int count = static_cast<int>(capsules().size());
  if (count > 20) throw Error("sample: more capsules than atlas cells");
  for (int c = 0; c < count; ++c) {
    // 7 is coprime with 20: a permutation, another each frame.
    l.cell[static_cast<std::size_t>(c)] =
        static_cast<int>((7 * static_cast<std::size_t>(c) + 3 * index) % 20);
    l.mirror[static_cast<std::size_t>(c)] = static_cast<int>((static_cast<std::size_t>(c) + index) % 4);
    l.capsule_of_cell[static_cast<std::size_t>(l.cell[static_cast<std::size_t>(c)])] = c;
  }
  return l;
}

/// A capsule's frame: its axis and two directions across it.
struct CapsuleFrame {
  Vec3 axis, ref, side;
  double length;
};

CapsuleFrame capsule_frame(const Capsule& c) {
  CapsuleFrame f;
  f.axis = (c.b - c.a).normalized();
  Vec3 ref = std::abs(f.axis.dot(Vec3::UnitZ())) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  f.ref = (ref - ref.dot(f.axis) * f.axis).normalized();
  f.side = f.axis.cross(f.ref);
  f.length = (c.b - c.a).norm();
  return f;
}

/// The chart coordinates (u around, s along; 0..1) of a rest point.
Vec2 chart_coordinates(const Capsule& c, const Vec3& q, double angle_offset) {
  const CapsuleFrame f = capsule_frame(c);
  const Vec3 d = q - c.a;
  const double theta = std::atan2(d.dot(f.side), d.dot(f.ref)) + angle_offset;  // (-pi, pi] (+2pi on a wrap)
  const double s = std::clamp((d.dot(f.axis) + c.radius * 1.6) / (f.length + 3.2 * c.radius), 0.0, 1.0);
  const double u = std::clamp((theta + kPi) / (2 * kPi + 1.2), 0.0, 1.0);
  return {u, s};
}

/// The six projection directions of a capsule's frame (SampleOptions::frame_textures):
/// 0/1 along +-ref, 2/3 along +-side, 4/5 along +-axis; and the plane's two
/// axes for each, with their extents from the capsule's start (mesh units).
struct PlanarChart {
  Vec3 normal, e1, e2;
  double lo1, hi1, lo2, hi2;
};

PlanarChart planar_chart(const Capsule& c, int direction) {
  const CapsuleFrame f = capsule_frame(c);
  const double r = 1.6 * c.radius;
  const double sign = direction % 2 == 0 ? 1.0 : -1.0;
  PlanarChart p;
  switch (direction / 2) {
    case 0:
      p = {sign * f.ref, f.axis, sign * f.side, -r, f.length + r, -r, r};
      break;
    case 1:
      p = {sign * f.side, f.axis, -sign * f.ref, -r, f.length + r, -r, r};
      break;
    default:
      p = {sign * f.axis, f.ref, sign * f.side, -r, r, -r, r};
      break;
  }
  return p;
}

/// The chart coordinates (0..1 each; outside when the point lies beyond the
/// chart's extent) of a rest point in one planar chart of a capsule.
Vec2 planar_coordinates(const Capsule& c, int direction, const Vec3& q) {
  const PlanarChart p = planar_chart(c, direction);
  const Vec3 d = q - c.a;
  return {(d.dot(p.e1) - p.lo1) / (p.hi1 - p.lo1), (d.dot(p.e2) - p.lo2) / (p.hi2 - p.lo2)};
}

/// Where a planar chart's coordinates land in a frame layout's atlas: the
/// capsule's cell, the direction's sub-cell (3 x 2), mirrored as the layout says.
Vec2 layout_uv(const FrameLayout& l, int capsule, int direction, const Vec2& us) {
  const auto k = static_cast<std::size_t>(capsule);
  const double u = std::clamp((l.mirror[k] & 1) ? 1.0 - us.x() : us.x(), 0.0, 1.0),
               s = std::clamp((l.mirror[k] & 2) ? 1.0 - us.y() : us.y(), 0.0, 1.0);
  const int column = l.cell[k] % 5, row = l.cell[k] / 5;
  const int sub_column = direction % 3, sub_row = direction / 3;
  return {0.2 * (column + (sub_column + 0.06 + 0.88 * u) / 3.0),
          0.25 * (row + (sub_row + 0.06 + 0.88 * s) / 2.0)};
}

/// Atlas tile (4 x 4) of a capsule chart and the UV of a rest point in it.
Vec2 chart_uv(const Capsule& c, const Vec3& q, double angle_offset) {
  const Vec2 us = chart_coordinates(c, q, angle_offset);
  const int tile = c.chart;
  const int column = tile % 4, row = tile / 4;  // the 4 x 4 atlas
  const double tu = column * 0.25, tv = row * 0.25;
  return {tu + 0.01 + 0.23 * us.x(), tv + 0.01 + 0.23 * us.y()};
}

/// Gives every face a chart (the capsule nearest its rest centroid) and UVs
/// in it; corners shared by faces of different charts or across a wrap get
/// their own UVs, as a capture's texture atlas has.
void assign_uvs(Mesh& mesh, const std::vector<Vec3>& rest) {
  const auto& caps = capsules();
  std::unordered_map<std::uint64_t, std::uint32_t> uv_of;  // (vertex, chart, wrap) -> uv index
  mesh.uvs.clear();
  mesh.uv_faces.clear();
  mesh.uv_faces.reserve(mesh.faces.size());
  for (const Tri& t : mesh.faces) {
    const Vec3 centroid = (rest[t[0]] + rest[t[1]] + rest[t[2]]) / 3.0;
    std::size_t best = 0;
    double best_d = 1e30;
    for (std::size_t i = 0; i < caps.size(); ++i) {
      const double d = capsule_distance(centroid, caps[i]);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    const Capsule& c = caps[best];
    // A face straddling the angular cut of its chart gets its low corners wrapped by 2pi.
    double theta[3];
    const CapsuleFrame f = capsule_frame(c);
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = rest[t[static_cast<std::size_t>(k)]] - c.a;
      theta[k] = std::atan2(d.dot(f.side), d.dot(f.ref));
    }
    const bool wraps = *std::max_element(theta, theta + 3) - *std::min_element(theta, theta + 3) > kPi;
    Tri uvt;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = t[static_cast<std::size_t>(k)];
      const int wrap = wraps && theta[k] < 0 ? 1 : 0;
      const std::uint64_t key = (std::uint64_t{v} << 8) | (best << 1) | static_cast<std::uint64_t>(wrap);
      auto [it, inserted] = uv_of.emplace(key, static_cast<std::uint32_t>(mesh.uvs.size()));
      if (inserted) mesh.uvs.push_back(chart_uv(c, rest[v], wrap ? 2 * kPi : 0.0));
      uvt[static_cast<std::size_t>(k)] = it->second;
    }
    mesh.uv_faces.push_back(uvt);
  }
}

/// The UVs of a frame layout (SampleOptions::frame_textures): every face in a
/// planar chart of a capsule, the nearest capsule and the direction its rest
/// normal faces most first, among the charts that hold its corners and where
/// it covers no part of the chart a face before it covers (the charts of a
/// capture's atlas do not overlap; a projection of a bent surface would).
void assign_layout_uvs(Mesh& mesh, const std::vector<Vec3>& rest, const FrameLayout& layout) {
  const auto& caps = capsules();
  constexpr int kGrid = 256;  // occupancy of each chart, in its coordinates (a few texels of a 1024 atlas)
  std::vector<std::vector<std::uint8_t>> occupied(caps.size() * 6);
  std::unordered_map<std::uint64_t, std::uint32_t> uv_of;  // (vertex, capsule, direction) -> uv index
  mesh.uvs.clear();
  mesh.uv_faces.clear();
  mesh.uv_faces.reserve(mesh.faces.size());
  std::vector<std::size_t> grid_cells;
  for (const Tri& t : mesh.faces) {
    const Vec3 centroid = (rest[t[0]] + rest[t[1]] + rest[t[2]]) / 3.0;
    const Vec3 normal = (rest[t[1]] - rest[t[0]]).cross(rest[t[2]] - rest[t[0]]).normalized();
    // Candidates: (distance to the capsule, facing, capsule, direction), nearest then most facing.
    struct Candidate {
      double distance, facing;
      std::size_t capsule;
      int direction;
    };
    std::vector<Candidate> candidates;
    for (std::size_t i = 0; i < caps.size(); ++i) {
      const double distance = capsule_distance(centroid, caps[i]);
      for (int d = 0; d < 6; ++d) {
        const double facing = planar_chart(caps[i], d).normal.dot(normal);
        bool inside = facing > 0.3;  // within 73 degrees: not a sliver in the chart
        for (int k = 0; k < 3 && inside; ++k) {
          const Vec2 us = planar_coordinates(caps[i], d, rest[t[static_cast<std::size_t>(k)]]);
          inside = us.x() >= 0 && us.x() <= 1 && us.y() >= 0 && us.y() <= 1;
        }
        if (inside) candidates.push_back({distance, facing, i, d});
      }
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.facing > b.facing;
    });
    // The grid cells whose centres the face covers in a chart.
    auto cells = [&](std::size_t capsule, int direction) {
      grid_cells.clear();
      Vec2 p[3];
      for (int k = 0; k < 3; ++k)
        p[k] = kGrid * planar_coordinates(caps[capsule], direction, rest[t[static_cast<std::size_t>(k)]]);
      const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
      if (!(std::abs(area) > 1e-12)) return;
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()})))),
                x1 = std::min(kGrid - 1,
                              static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()})))),
                y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()})))),
                y1 = std::min(kGrid - 1,
                              static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const Vec2 q(x + 0.5, y + 0.5);
          auto edge = [&](const Vec2& a, const Vec2& b) {
            return ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x()) / area;
          };
          if (edge(p[1], p[2]) > 0 && edge(p[2], p[0]) > 0 && edge(p[0], p[1]) > 0)
            grid_cells.push_back(static_cast<std::size_t>(y) * kGrid + static_cast<std::size_t>(x));
        }
    };
    std::size_t capsule = 0;
    int direction = 0;
    bool placed = false;
    for (const Candidate& c : candidates) {
      std::vector<std::uint8_t>& grid = occupied[c.capsule * 6 + static_cast<std::size_t>(c.direction)];
      if (grid.empty()) grid.assign(static_cast<std::size_t>(kGrid) * kGrid, 0);
      cells(c.capsule, c.direction);
      if (std::any_of(grid_cells.begin(), grid_cells.end(), [&](std::size_t g) { return grid[g] != 0; }))
        continue;
      for (const std::size_t g : grid_cells) grid[g] = 1;
      capsule = c.capsule;
      direction = c.direction;
      placed = true;
      break;
    }
    if (!placed) {  // every chart that holds it is taken there (or none holds it): the nearest, facing most
      if (!candidates.empty()) {
        capsule = candidates.front().capsule;
        direction = candidates.front().direction;
      } else {
        double best = 1e30, facing = -2.0;
        for (std::size_t i = 0; i < caps.size(); ++i) {
          const double distance = capsule_distance(centroid, caps[i]);
          if (distance < best) {
            best = distance;
            capsule = i;
          }
        }
        for (int d = 0; d < 6; ++d) {
          const double f = planar_chart(caps[capsule], d).normal.dot(normal);
          if (f > facing) {
            facing = f;
            direction = d;
          }
        }
      }
    }
    Tri uvt;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = t[static_cast<std::size_t>(k)];
      const std::uint64_t key =
          (std::uint64_t{v} << 8) | (capsule << 3) | static_cast<std::uint64_t>(direction);
      auto [it, inserted] = uv_of.emplace(key, static_cast<std::uint32_t>(mesh.uvs.size()));
      if (inserted)
        mesh.uvs.push_back(layout_uv(layout, static_cast<int>(capsule), direction,
                                     planar_coordinates(caps[capsule], direction, rest[v])));
      uvt[static_cast<std::size_t>(k)] = it->second;
    }
    mesh.uv_faces.push_back(uvt);
  }
}

std::pair<Vec3, Vec3> rest_bounds() {
  Vec3 lo = Vec3::Constant(1e30), hi = Vec3::Constant(-1e30);
  for (const Capsule& c : capsules()) {
    for (const Vec3& p : {c.a, c.b}) {
      lo = lo.cwiseMin(p - Vec3::Constant(c.radius + 5));
      hi = hi.cwiseMax(p + Vec3::Constant(c.radius + 5));
    }
  }
  return {lo, hi};
}

/// Deterministic sub-cell shift of frame i's grid (a low-discrepancy sequence).
Vec3 grid_shift(std::size_t i, double h) {
  const double n = static_cast<double>(i);
  auto frac = [](double x) { return x - std::floor(x); };
  return h * Vec3(frac(0.5 + n * 0.7548776662), frac(0.5 + n * 0.5698402910), frac(0.5 + n * 0.3247179572));
}

/// Keeps the largest connected component (a small feature cut by the grid
/// can leave a floater of a few vertices).
void keep_largest_component(Mesh& mesh) {
  std::size_t count = 0;
  const std::vector<std::uint32_t> label = face_components(mesh, &count);
  if (count <= 1) return;
  std::vector<std::size_t> size(count, 0);
  for (std::uint32_t l : label) ++size[l];
  const auto keep = static_cast<std::uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<std::uint32_t> remap(mesh.positions.size(), UINT32_MAX);
  Mesh out;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (label[f] != keep) continue;
    Tri t = mesh.faces[f];
    for (std::uint32_t& v : t) {
      if (remap[v] == UINT32_MAX) {
        remap[v] = static_cast<std::uint32_t>(out.positions.size());
        out.positions.push_back(mesh.positions[v]);
      }
      v = remap[v];
    }
    out.faces.push_back(t);
  }
  mesh = std::move(out);
}

/// The rest surface's point nearest `q` (Newton steps along the field's gradient).
Vec3 project_to_rest_surface(Vec3 q, double h) {
  const double e = 1e-3 * h;
  for (int step = 0; step < 4; ++step) {
    const double d = rest_field(q);
    const Vec3 g((rest_field(q + Vec3(e, 0, 0)) - rest_field(q - Vec3(e, 0, 0))) / (2 * e),
                 (rest_field(q + Vec3(0, e, 0)) - rest_field(q - Vec3(0, e, 0))) / (2 * e),
                 (rest_field(q + Vec3(0, 0, e)) - rest_field(q - Vec3(0, 0, e))) / (2 * e));
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-12)) break;
    q -= (d / g2) * g;
    if (std::abs(d) < 1e-4 * h) break;
  }
  return q;
}

/// Splits the edges the skinning stretched. A capture polygonizes the posed surface, so its
/// triangles follow that surface; the rest triangles skinned corner by corner leave it where
/// the skinning stretches them (on the figure before its arms hung clear, up to 6 times across
/// the forearm-hip web; a face's middle then lay 15 mm off the posed surface). Each posed edge longer than
/// the grid spacing `h` and than `kStretch` times its rest length is halved at the rest surface's point
/// nearest its rest midpoint, posed exactly (so the new vertex's rest point is its ground truth too), round
/// after round until none is left (at most 6 rounds); a face with one, two or three halved
/// edges becomes two, three or four.
void split_stretched_edges(Mesh& mesh, std::vector<Vec3>& rest, const Skinning& skin, double h) {
  constexpr double kStretch = 1.2;
  for (int round = 0; round < 6; ++round) {
    std::unordered_map<std::uint64_t, std::uint32_t> mid;
    auto key = [](std::uint32_t a, std::uint32_t b) {
      return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
    };
    std::vector<std::pair<std::uint32_t, std::uint32_t>> split;
    for (const Tri& t : mesh.faces)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
        const double posed = (mesh.positions[a] - mesh.positions[b]).norm();
        if (posed <= h || posed <= kStretch * (rest[a] - rest[b]).norm()) continue;
        if (mid.emplace(key(a, b), 0).second) split.emplace_back(a, b);
      }
    if (split.empty()) return;
    const std::size_t first = mesh.positions.size();
    mesh.positions.resize(first + split.size());
    rest.resize(first + split.size());
    parallel_for(split.size(), [&](std::size_t i0, std::size_t i1) {
      for (std::size_t i = i0; i < i1; ++i) {
        const auto [a, b] = split[i];
        rest[first + i] = project_to_rest_surface(0.5 * (rest[a] + rest[b]), h);
        mesh.positions[first + i] = skin(rest[first + i]);
      }
    });
    for (std::size_t i = 0; i < split.size(); ++i)
      mid[key(split[i].first, split[i].second)] = static_cast<std::uint32_t>(first + i);
    std::vector<Tri> faces;
    faces.reserve(mesh.faces.size() + 2 * split.size());
    for (const Tri& t : mesh.faces) {
      std::array<std::int64_t, 3> m{};  // the midpoint of edge (t[k], t[k+1]), or -1
      int count = 0;
      for (int k = 0; k < 3; ++k) {
        const auto it =
            mid.find(key(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]));
        m[static_cast<std::size_t>(k)] = it == mid.end() ? std::int64_t{-1} : std::int64_t{it->second};
        count += it != mid.end();
      }
      if (count == 0) {
        faces.push_back(t);
        continue;
      }
      if (count == 3) {
        const auto m0 = static_cast<std::uint32_t>(m[0]), m1 = static_cast<std::uint32_t>(m[1]),
                   m2 = static_cast<std::uint32_t>(m[2]);
        faces.push_back({t[0], m0, m2});
        faces.push_back({m0, t[1], m1});
        faces.push_back({m2, m1, t[2]});
        faces.push_back({m0, m1, m2});
        continue;
      }
      // Turn the face so that edge 0 is halved and, with two, edge 1 too.
      int r = 0;
      while (m[static_cast<std::size_t>(r)] < 0 ||
             (count == 2 && m[static_cast<std::size_t>((r + 1) % 3)] < 0))
        ++r;
      const std::uint32_t a = t[static_cast<std::size_t>(r)], b = t[static_cast<std::size_t>((r + 1) % 3)],
                          c = t[static_cast<std::size_t>((r + 2) % 3)];
      const auto mab = static_cast<std::uint32_t>(m[static_cast<std::size_t>(r)]);
      if (count == 1) {
        faces.push_back({a, mab, c});
        faces.push_back({mab, b, c});
        continue;
      }
      const auto mbc = static_cast<std::uint32_t>(m[static_cast<std::size_t>((r + 1) % 3)]);
      faces.push_back({mab, b, mbc});
      // The quad a, mab, mbc, c cut along its shorter posed diagonal.
      if ((mesh.positions[a] - mesh.positions[mbc]).squaredNorm() <=
          (mesh.positions[mab] - mesh.positions[c]).squaredNorm()) {
        faces.push_back({a, mab, mbc});
        faces.push_back({a, mbc, c});
      } else {
        faces.push_back({a, mab, c});
        faces.push_back({mab, mbc, c});
      }
    }
    mesh.faces = std::move(faces);
  }
}

/// The posed frame remeshed to about `vertices` vertices (a studio reconstructs finely and
/// decimates; a polygonizer's grid coarser than a forearm would make every frame's shape differ by
/// tens of millimetres): each new vertex at the rest surface's point nearest the rest point under
/// it (barycentric in the fine frame's face), posed exactly, so that every vertex is still its
/// rest point skinned.
void remesh_down(SampleFrame& frame, const Skinning& skin, std::size_t vertices, double h) {
  RemeshOptions ro;
  ro.target_vertices = vertices;
  Mesh coarse = remesh(frame.mesh, ro).mesh;
  const TriangleBvh fine(frame.mesh, /*signs=*/false);
  std::vector<Vec3> rest(coarse.positions.size());
  parallel_for(coarse.positions.size(), [&](std::size_t v0, std::size_t v1) {
    for (std::size_t v = v0; v < v1; ++v) {
      const ClosestPoint c = fine.closest(coarse.positions[v]);
      const Tri& f = frame.mesh.faces[c.face];
      rest[v] =
          project_to_rest_surface(c.barycentric[0] * frame.rest[f[0]] + c.barycentric[1] * frame.rest[f[1]] +
                                      c.barycentric[2] * frame.rest[f[2]],
                                  h);
      coarse.positions[v] = skin(rest[v]);
    }
  });
  frame.mesh = Mesh{};
  frame.mesh.positions = std::move(coarse.positions);
  frame.mesh.faces = std::move(coarse.faces);
  frame.rest = std::move(rest);
}

/// One frame: the rest shape polygonized on a grid of spacing `h` moved by `shift`, posed by `T`
/// (stretched edges split), remeshed to about `vertices` vertices when that is not 0.
SampleFrame make_frame(const std::array<Affine, kBones.size()>& T, double h, const Vec3& shift, double time,
                       std::size_t vertices, const FrameLayout* layout = nullptr) {
  const auto [lo, hi] = rest_bounds();
  SampleFrame frame;
  frame.mesh = polygonize(lo, hi, h, shift);
  keep_largest_component(frame.mesh);
  // The rest mesh's vertices are the ground truth; the frame is that mesh skinned.
  frame.rest = frame.mesh.positions;
  const Skinning skin(T);
  for (Vec3& v : frame.mesh.positions) v = skin(v);
  split_stretched_edges(frame.mesh, frame.rest, skin, h);
  if (vertices > 0) remesh_down(frame, skin, vertices, h);
  frame.time = time;
  if (layout)
    assign_layout_uvs(frame.mesh, frame.rest, *layout);
  else
    assign_uvs(frame.mesh, frame.rest);
  return frame;
}

}  // namespace

SampleFigure::SampleFigure(const SampleOptions& options) : options_(options) {
  if (options.frames == 0) throw Error("sample: frames must be at least 1");
  if (options.target_faces < 500 || options.target_faces > 5'000'000) {
    throw Error("sample: target faces must be between 500 and 5000000");
  }
  if (!(options.fps > 0.0)) throw Error("sample: fps must be positive");
  // Faces grow as 1/h^2: measure once on a coarse grid, then scale.
  // Fewer faces than kPolygonizedFaces: polygonized at that many, remeshed down.
  const std::size_t polygonized = std::max(options.target_faces, kPolygonizedFaces);
  remesh_vertices_ = options.target_faces < kPolygonizedFaces ? options.target_faces / 2 + 2 : 0;
  const auto T = pose_at(0.0, 0.0);
  spacing_ = 40.0;
  for (int round = 0; round < 2; ++round) {
    const SampleFrame f = make_frame(T, spacing_, Vec3::Constant(0.5 * spacing_), 0.0, 0);
    if (f.mesh.faces.empty()) throw Error("sample: calibration produced no surface");
    spacing_ *= std::sqrt(static_cast<double>(f.mesh.faces.size()) / static_cast<double>(polygonized));
  }
}

SampleFrame SampleFigure::frame(std::size_t index) const {
  const double t = static_cast<double>(index) / options_.fps;
  if (options_.frame_textures) {
    const FrameLayout layout = frame_layout(index);
    return make_frame(pose_at(t, options_.motion), spacing_, grid_shift(index, spacing_), t, remesh_vertices_,
                      &layout);
  }
  return make_frame(pose_at(t, options_.motion), spacing_, grid_shift(index, spacing_), t, remesh_vertices_);
}

Vec3 sample_colour(const Vec3& q) {
  // Three smooth waves per channel (wavelengths 130..500 mm: smooth at the
  // scale of a capture's triangles, so that the truth is what the surface
  // shows, not what linear interpolation across a face does to it), in 25..230.
  auto wave = [&](const Vec3& k, double phase) { return std::sin(k.dot(q) / 3.0 + phase); };
  const double r = 0.5 + 0.2 * wave({0.031, 0.012, 0.0}, 0.3) + 0.15 * wave({0.0, 0.05, 0.04}, 1.1) +
                   0.05 * wave({0.11, 0.0, 0.09}, 2.0);
  const double g = 0.5 + 0.2 * wave({0.0, 0.021, 0.033}, 0.7) + 0.15 * wave({0.045, 0.0, 0.02}, 2.4) +
                   0.05 * wave({0.0, 0.13, 0.1}, 0.2);
  const double b = 0.5 + 0.2 * wave({0.024, 0.03, 0.0}, 1.9) + 0.15 * wave({0.01, 0.0, 0.052}, 0.5) +
                   0.05 * wave({0.12, 0.1, 0.0}, 1.4);
  return 255.0 * Vec3(r, g, b);
}

double sample_brightness(std::size_t index, double fps) {
  return 0.85 + 0.15 * std::cos(2.0 * kPi * static_cast<double>(index) / fps / 2.0);
}

Image paint_frame_texture(const SampleFrame& frame, std::uint32_t size, double brightness) {
  if (frame.mesh.uv_faces.size() != frame.mesh.faces.size() ||
      frame.rest.size() != frame.mesh.positions.size())
    throw Error("sample: a frame without UVs or rest points");
  const int n = static_cast<int>(size);
  Image out(n, n);
  std::vector<std::uint8_t> painted(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  // Each face's UV triangle rasterized: a texel centre inside it gets the
  // field at the rest point with the texel's barycentric weights.
  const Mesh& m = frame.mesh;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Tri& t = m.uv_faces[f];
    const Tri& v = m.faces[f];
    Vec2 p[3];
    for (int k = 0; k < 3; ++k) {
      const Vec2& uv = m.uvs[t[static_cast<std::size_t>(k)]];
      p[k] = Vec2(uv.x() * n - 0.5, (1.0 - uv.y()) * n - 0.5);  // texel coordinates of the centres
    }
    const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()})))),
              x1 = std::min(n - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()})))),
              y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()})))),
              y1 = std::min(n - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Vec2 q(x, y);
        auto edge = [&](const Vec2& a, const Vec2& b) {
          return ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x()) / area;
        };
        const double w0 = edge(p[1], p[2]), w1 = edge(p[2], p[0]), w2 = edge(p[0], p[1]);
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        const Vec3 r = w0 * frame.rest[v[0]] + w1 * frame.rest[v[1]] + w2 * frame.rest[v[2]];
        out.set(x, y, to_rgb(brightness * sample_colour(r)));
        painted[static_cast<std::size_t>(y) * static_cast<std::size_t>(n) + static_cast<std::size_t>(x)] = 1;
      }
  }
  // A gutter of four texels around the charts (their neighbours' mean), so
  // that bilinear look-ups at a chart's edge stay in its colours; grey beyond.
  for (int ring = 0; ring < 4; ++ring) {
    std::vector<std::pair<std::size_t, Rgb>> fill;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::size_t i =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(n) + static_cast<std::size_t>(x);
        if (painted[i]) continue;
        Vec3 sum = Vec3::Zero();
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= n || yy >= n) continue;
            if (!painted[static_cast<std::size_t>(yy) * static_cast<std::size_t>(n) +
                         static_cast<std::size_t>(xx)])
              continue;
            const Rgb c = out.at(xx, yy);
            sum += Vec3(c[0], c[1], c[2]);
            ++count;
          }
        if (count > 0) fill.emplace_back(i, to_rgb(sum / count));
      }
    for (const auto& [i, c] : fill) {
      out.set(static_cast<int>(i % static_cast<std::size_t>(n)),
              static_cast<int>(i / static_cast<std::size_t>(n)), c);
      painted[i] = 1;
    }
  }
  for (std::size_t i = 0; i < painted.size(); ++i)
    if (!painted[i]) out.rgb[3 * i] = out.rgb[3 * i + 1] = out.rgb[3 * i + 2] = 128;
  return out;
}

Vec3 SampleFigure::pose(const Vec3& rest, std::size_t index) const {
  return Skinning(pose_at(static_cast<double>(index) / options_.fps, options_.motion))(rest);
}

double SampleFigure::rest_distance(const Vec3& q) { return rest_field(q); }

SampleFrame SampleFigure::rest_frame() const {
  return make_frame(pose_at(0.0, 0.0), spacing_, Vec3::Constant(0.5 * spacing_), 0.0, remesh_vertices_);
}

std::vector<std::uint8_t> sample_texture(std::uint32_t size) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(size) * size * 3);
  for (std::uint32_t y = 0; y < size; ++y)
    for (std::uint32_t x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size, v = 1.0 - (y + 0.5) / size;  // image rows run top-down
      const int tile = static_cast<int>(u * 4) + 4 * static_cast<int>(v * 4);
      // One hue per tile, a checker of 16 x 16 squares per tile, darker on the lines.
      const double hue = tile / 16.0 * 6.0;
      const double r = std::clamp(std::abs(hue - 3.0) - 1.0, 0.0, 1.0);
      const double g = std::clamp(2.0 - std::abs(hue - 2.0), 0.0, 1.0);
      const double b = std::clamp(2.0 - std::abs(hue - 4.0), 0.0, 1.0);
      const bool checker = (static_cast<int>(u * 64) + static_cast<int>(v * 64)) % 2 == 0;
      const double shade = checker ? 0.95 : 0.7;
      std::uint8_t* px = &img[(static_cast<std::size_t>(y) * size + x) * 3];
      px[0] = static_cast<std::uint8_t>(255 * (0.25 + 0.75 * r) * shade);
      px[1] = static_cast<std::uint8_t>(255 * (0.25 + 0.75 * g) * shade);
      px[2] = static_cast<std::uint8_t>(255 * (0.25 + 0.75 * b) * shade);
    }
  return img;
}

SampleWriteResult write_sample(const std::filesystem::path& dir, const SampleOptions& options,
                               const std::function<void(std::size_t)>& progress) {
  namespace fs = std::filesystem;
  const SampleFigure figure(options);
  OutputSet outputs;
  outputs.make_folder(dir / "frames");
  outputs.make_folder(dir / "rest");
  const fs::path texture = dir / "frames" / "texture.png";
  const int size = static_cast<int>(options.texture_size);
  auto png_of = [&](const std::vector<std::uint8_t>& img, const fs::path& path) {
    std::string png;
    const auto append = [](void* context, void* data, int bytes) {
      static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                                 static_cast<std::size_t>(bytes));
    };
    if (!stbi_write_png_to_func(append, &png, size, size, 3, img.data(), size * 3))
      throw IoError(fmt::format("{}: cannot encode the texture", path.string()));
    return png;
  };
  if (!options.frame_textures) outputs.write(texture, png_of(sample_texture(options.texture_size), texture));
  SampleWriteResult result;
  result.grid_spacing = figure.grid_spacing();
  result.min_faces = result.min_vertices = SIZE_MAX;
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t i = 0; i < options.frames; ++i) {
    SampleFrame f = figure.frame(i);
    const std::string name = fmt::format("{:05d}", i);
    f.mesh.texture_path = texture.string();
    if (options.frame_textures) {
      f.mesh.texture_path = (dir / "frames" / (name + ".png")).string();
      const Image painted = paint_frame_texture(f, options.texture_size, sample_brightness(i, options.fps));
      outputs.write(f.mesh.texture_path, png_of(painted.rgb, f.mesh.texture_path));
    }
    f.mesh.material_name = "figure";
    for (const FileContent& file : format_mesh(dir / "frames" / (name + ".obj"), f.mesh))
      outputs.write(file.path, file.bytes);
    Mesh rest;
    rest.positions = f.rest;
    rest.faces = f.mesh.faces;
    WriteOptions wo;
    wo.write_uvs = false;
    for (const FileContent& file : format_mesh(dir / "rest" / (name + ".ply"), rest, wo))
      outputs.write(file.path, file.bytes);
    result.min_faces = std::min(result.min_faces, f.mesh.faces.size());
    result.max_faces = std::max(result.max_faces, f.mesh.faces.size());
    result.min_vertices = std::min(result.min_vertices, f.mesh.positions.size());
    result.max_vertices = std::max(result.max_vertices, f.mesh.positions.size());
    frames.push_back({{"frame", i},
                      {"time", f.time},
                      {"vertices", f.mesh.positions.size()},
                      {"faces", f.mesh.faces.size()}});
    ++result.frames;
    if (progress) progress(i + 1);
  }
  nlohmann::json meta = {
      {"generator", "tempomesh sample"},
      {"units", "mm"},
      {"up", "+Y"},
      {"fps", options.fps},
      {"frames", options.frames},
      {"target_faces", options.target_faces},
      {"motion", options.motion},
      {"frame_textures", options.frame_textures},
      {"grid_spacing_mm", figure.grid_spacing()},
      {"layout",
       {{"frames", options.frame_textures
                       ? "frames/%05d.obj (+ .mtl, %05d.png: each frame its own UV layout and "
                         "texture, painted from a colour field on the rest surface)"
                       : "frames/%05d.obj (+ .mtl, texture.png)"},
        {"ground_truth", "rest/%05d.ply: frame's triangles with each vertex at its rest-pose point"}}},
      {"per_frame", frames}};
  if (options.sound) {
    const std::vector<std::uint8_t> wav = wav_bytes(sample_sound(options));
    outputs.write(dir / "audio.wav", std::string_view(reinterpret_cast<const char*>(wav.data()), wav.size()));
    meta["sound"] = {{"file", "audio.wav"},
                     {"rate", kSampleSoundRate},
                     {"channels", 1},
                     {"click_frames", sample_click_frames(options)},
                     {"click", "a 4 ms 2 kHz burst starting at its frame's time (frame / fps)"}};
  }
  outputs.write(dir / "sample.json", meta.dump(2) + '\n');
  outputs.commit();
  return result;
}

std::vector<std::size_t> sample_click_frames(const SampleOptions& options) {
  std::vector<std::size_t> frames;
  for (double t = 0.5;; t += 1.0) {
    const auto f = static_cast<std::size_t>(std::llround(t * options.fps));
    if (f >= options.frames) break;
    frames.push_back(f);
  }
  return frames;
}

Sound sample_sound(const SampleOptions& options) {
  Sound s;
  s.rate = kSampleSoundRate;
  s.channels = 1;
  const auto at = [&](std::size_t frame) {
    return static_cast<std::size_t>(std::llround(static_cast<double>(frame) * s.rate / options.fps));
  };
  s.samples.resize(at(options.frames));
  for (std::size_t i = 0; i < s.samples.size(); ++i)
    s.samples[i] = static_cast<float>(0.02 * std::sin(2.0 * kPi * 110.0 * static_cast<double>(i) / s.rate));
  const std::size_t burst = static_cast<std::size_t>(s.rate) / 250;  // 4 ms
  for (std::size_t f : sample_click_frames(options))
    for (std::size_t i = 0; i < burst && at(f) + i < s.samples.size(); ++i) {
      const double window =
          0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(burst));
      s.samples[at(f) + i] +=
          static_cast<float>(0.8 * window * std::sin(2.0 * kPi * 2000.0 * static_cast<double>(i) / s.rate));
    }
  return s;
}

std::vector<std::filesystem::path> sample_files(const std::filesystem::path& dir,
                                                const SampleOptions& options) {
  std::vector<std::filesystem::path> files = {dir / "sample.json"};
  if (options.sound) files.push_back(dir / "audio.wav");
  if (!options.frame_textures) files.push_back(dir / "frames" / "texture.png");
  for (std::size_t i = 0; i < options.frames; ++i) {
    const std::string name = fmt::format("{:05d}", i);
    if (options.frame_textures) files.push_back(dir / "frames" / (name + ".png"));
    files.push_back(dir / "frames" / (name + ".obj"));
    files.push_back(dir / "frames" / (name + ".mtl"));
    files.push_back(dir / "rest" / (name + ".ply"));
  }
  return files;
}

}  // namespace tempomesh
