#include "tempomesh/remesh/remesh.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/eval/bvh.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <map>
#include <memory>
#include <numeric>
#include <numbers>
#include <unordered_map>

namespace tempomesh {
namespace {

struct Traits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::PrevHalfedge);
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;
using VH = OMesh::VertexHandle;
using EH = OMesh::EdgeHandle;
using HH = OMesh::HalfedgeHandle;
using FH = OMesh::FaceHandle;

Vec3 to_vec(const OMesh::Point& p) { return {p[0], p[1], p[2]}; }
OMesh::Point to_point(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

/// Unnormalised normal of face `f` with vertex `moved` placed at `at`.
Vec3 face_normal_with(const OMesh& m, FH f, VH moved, const Vec3& at) {
  Vec3 p[3];
  int k = 0;
  for (VH v : m.fv_range(f)) p[k++] = v == moved ? at : to_vec(m.point(v));
  return (p[1] - p[0]).cross(p[2] - p[0]);
}

Vec3 face_normal(const OMesh& m, FH f) { return face_normal_with(m, f, VH(), Vec3::Zero()); }

/// Smallest and largest angle of face `f`, radians.
std::pair<double, double> face_angles(const OMesh& m, FH f) {
  Vec3 p[3];
  int k = 0;
  for (VH v : m.fv_range(f)) p[k++] = to_vec(m.point(v));
  return triangle_angle_range(p[0], p[1], p[2]);
}

class Remesher {
 public:
  Remesher(const Mesh& input, const RemeshOptions& o, RemeshReport& report)
      : in_(input), o_(o), report_(report), bvh_(input) {
    build();
  }

  void run(double L) {
    L_ = L;
    for (int it = 0; it < o_.iterations; ++it) {
      split_long();
      collapse_short();
      flip_valence();
      relax_and_project();
    }
    angle_pass();
    mesh_.garbage_collection();
  }

  Mesh result() const {
    Mesh out;
    out.positions.reserve(mesh_.n_vertices());
    for (VH v : mesh_.vertices()) out.positions.push_back(to_vec(mesh_.point(v)));
    out.faces.reserve(mesh_.n_faces());
    for (FH f : mesh_.faces()) {
      Tri t;
      int k = 0;
      for (VH v : mesh_.fv_range(f)) t[static_cast<std::size_t>(k++)] = static_cast<std::uint32_t>(v.idx());
      out.faces.push_back(t);
    }
    return out;
  }

  /// Keys (min << 32 | max, output vertex indices) of the constrained edges of `result()`.
  std::vector<std::uint64_t> constrained_edges() const {
    std::vector<std::uint64_t> keys;
    for (EH e : mesh_.edges()) {
      if (!constrained(e)) continue;
      const HH h = mesh_.halfedge_handle(e, 0);
      const std::uint64_t a = static_cast<std::uint64_t>(mesh_.from_vertex_handle(h).idx());
      const std::uint64_t b = static_cast<std::uint64_t>(mesh_.to_vertex_handle(h).idx());
      keys.push_back((std::min(a, b) << 32) | std::max(a, b));
    }
    std::sort(keys.begin(), keys.end());
    return keys;
  }

  std::size_t feature_edges() const {
    std::size_t n = 0;
    for (EH e : mesh_.edges()) n += mesh_.status(e).feature() || mesh_.is_boundary(e);
    return n;
  }

 private:
  [[nodiscard]] bool constrained(EH e) const { return mesh_.status(e).feature() || mesh_.is_boundary(e); }
  /// A vertex on a constrained line (or a corner of several lines).
  [[nodiscard]] bool on_line(VH v) const { return mesh_.status(v).feature() || mesh_.is_boundary(v); }

  void build() {
    mesh_.reserve(in_.positions.size(), 3 * in_.faces.size(), in_.faces.size());
    std::vector<VH> vh(in_.positions.size());
    for (std::size_t i = 0; i < in_.positions.size(); ++i) vh[i] = mesh_.add_vertex(to_point(in_.positions[i]));
    std::vector<FH> fh(in_.faces.size());
    for (std::size_t f = 0; f < in_.faces.size(); ++f) {
      const Tri& t = in_.faces[f];
      fh[f] = mesh_.add_face(vh[t[0]], vh[t[1]], vh[t[2]]);
      if (!fh[f].is_valid()) {
        // A non-manifold configuration: give this face its own vertices.
        const VH a = mesh_.add_vertex(to_point(in_.positions[t[0]]));
        const VH b = mesh_.add_vertex(to_point(in_.positions[t[1]]));
        const VH c = mesh_.add_vertex(to_point(in_.positions[t[2]]));
        fh[f] = mesh_.add_face(a, b, c);
        ++report_.non_manifold_faces_split;
      }
    }
    // Constrained edges: UV seams and sharp features.
    const bool uv = o_.keep_uv_seams && in_.has_uvs();
    const double cos_feature = o_.feature_angle > 0 ? std::cos(o_.feature_angle * std::numbers::pi / 180.0) : -2.0;
    std::unordered_map<int, std::uint32_t> input_face;  // OpenMesh face -> input face
    input_face.reserve(fh.size());
    for (std::size_t f = 0; f < fh.size(); ++f) input_face[fh[f].idx()] = static_cast<std::uint32_t>(f);
    auto uv_of = [&](FH f, VH v) {
      const std::uint32_t fi = input_face.at(f.idx());
      const Tri& t = in_.faces[fi];
      for (int k = 0; k < 3; ++k) {
        if (vh[t[static_cast<std::size_t>(k)]] == v) return in_.uv_faces[fi][static_cast<std::size_t>(k)];
      }
      return UINT32_MAX;  // a split-off non-manifold face
    };
    for (EH e : mesh_.edges()) {
      if (mesh_.is_boundary(e)) continue;
      const HH h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
      const FH f0 = mesh_.face_handle(h0), f1 = mesh_.face_handle(h1);
      bool feature = false;
      if (uv) {
        const VH a = mesh_.from_vertex_handle(h0), b = mesh_.to_vertex_handle(h0);
        feature = uv_of(f0, a) != uv_of(f1, a) || uv_of(f0, b) != uv_of(f1, b);
      }
      if (!feature && cos_feature > -2.0) {
        const Vec3 n0 = face_normal(mesh_, f0), n1 = face_normal(mesh_, f1);
        const double l = n0.norm() * n1.norm();
        feature = l > 0 && n0.dot(n1) / l < cos_feature;
      }
      if (feature) mesh_.status(e).set_feature(true);
    }
    // Vertices on lines; corners are locked: where lines meet or end (not
    // exactly two constrained edges) and where a line turns by more than the
    // feature angle (the corners of a square's outline).
    const double cos_turn = std::cos(std::max(o_.feature_angle, 30.0) * std::numbers::pi / 180.0);
    for (VH v : mesh_.vertices()) {
      int n = 0;
      Vec3 dir[2];
      for (HH h : mesh_.voh_range(v)) {
        if (!constrained(mesh_.edge_handle(h))) continue;
        if (n < 2) dir[n] = (to_vec(mesh_.point(mesh_.to_vertex_handle(h))) - to_vec(mesh_.point(v))).normalized();
        ++n;
      }
      if (n > 0) mesh_.status(v).set_feature(true);
      // Straight on: the two directions are opposite (dot -1); a turn of theta gives -cos(theta).
      if (n > 0 && (n != 2 || -dir[0].dot(dir[1]) < cos_turn)) mesh_.status(v).set_locked(true);
    }
  }

  void split_long() {
    const double hi = 4.0 / 3.0 * L_;
    const std::size_t n = mesh_.n_edges();
    for (std::size_t i = 0; i < n; ++i) {
      const EH e = mesh_.edge_handle(static_cast<int>(i));
      if (mesh_.status(e).deleted() || mesh_.calc_edge_length(e) <= hi) continue;
      const HH h = mesh_.halfedge_handle(e, 0);
      const VH a = mesh_.from_vertex_handle(h), b = mesh_.to_vertex_handle(h);
      const bool feature = mesh_.status(e).feature();
      const VH m = mesh_.add_vertex((mesh_.point(a) + mesh_.point(b)) * 0.5);
      mesh_.split(e, m);
      if (feature || mesh_.is_boundary(m)) mesh_.status(m).set_feature(true);
      if (feature) {
        for (HH o : mesh_.voh_range(m)) {
          const VH t = mesh_.to_vertex_handle(o);
          if (t == a || t == b) mesh_.status(mesh_.edge_handle(o)).set_feature(true);
        }
      }
    }
  }

  [[nodiscard]] bool collapse_ok(HH h) {  // OpenMesh's is_collapse_ok is not const
    const VH v0 = mesh_.from_vertex_handle(h), v1 = mesh_.to_vertex_handle(h);
    const EH e = mesh_.edge_handle(h);
    if (mesh_.status(v0).locked()) return false;
    // A vertex on a line may only slide along it.
    if (on_line(v0) && !constrained(e)) return false;
    if (constrained(e) && !on_line(v1)) return false;
    const Vec3 p1 = to_vec(mesh_.point(v1));
    const double hi = 4.0 / 3.0 * L_;
    for (VH n : mesh_.vv_range(v0)) {
      if (n != v1 && (to_vec(mesh_.point(n)) - p1).norm() > hi) return false;
    }
    // No face may flip or degenerate.
    const FH fl = mesh_.face_handle(h), fr = mesh_.face_handle(mesh_.opposite_halfedge_handle(h));
    for (FH f : mesh_.vf_range(v0)) {
      if (f == fl || f == fr) continue;
      const Vec3 before = face_normal(mesh_, f), after = face_normal_with(mesh_, f, v0, p1);
      const double lb = before.norm(), la = after.norm();
      if (la <= 1e-12 * L_ * L_) return false;
      if (lb > 0 && before.dot(after) / (lb * la) < 0.5) return false;  // more than 60 degrees of turn
    }
    return mesh_.is_collapse_ok(h);  // the link condition, last: it is the costliest test
  }

  void collapse_short() {
    const double lo = 4.0 / 5.0 * L_;
    const std::size_t n = mesh_.n_edges();
    for (std::size_t i = 0; i < n; ++i) {
      const EH e = mesh_.edge_handle(static_cast<int>(i));
      if (mesh_.status(e).deleted() || mesh_.calc_edge_length(e) >= lo) continue;
      const HH h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
      if (collapse_ok(h0)) collapse(h0);
      else if (collapse_ok(h1)) collapse(h1);
    }
  }

  /// Collapses v0 into v1 along h. Each wing triangle (v0, v1, w) loses one of
  /// its edges (v0, w) and (v1, w); whichever OpenMesh keeps must stay
  /// constrained when either was, or a seam or feature line would be cut.
  void collapse(HH h) {
    const VH v0 = mesh_.from_vertex_handle(h), v1 = mesh_.to_vertex_handle(h);
    VH wing[2];
    bool keep[2] = {false, false};
    const HH sides[2] = {h, mesh_.opposite_halfedge_handle(h)};
    for (int s = 0; s < 2; ++s) {
      if (mesh_.is_boundary(sides[s])) continue;
      wing[s] = mesh_.to_vertex_handle(mesh_.next_halfedge_handle(sides[s]));
      const HH a = mesh_.find_halfedge(v0, wing[s]), b = mesh_.find_halfedge(v1, wing[s]);
      keep[s] = (a.is_valid() && mesh_.status(mesh_.edge_handle(a)).feature()) ||
                (b.is_valid() && mesh_.status(mesh_.edge_handle(b)).feature());
    }
    mesh_.collapse(h);
    for (int s = 0; s < 2; ++s) {
      if (!keep[s]) continue;
      const HH kept = mesh_.find_halfedge(v1, wing[s]);
      if (kept.is_valid()) mesh_.status(mesh_.edge_handle(kept)).set_feature(true);
    }
  }

  [[nodiscard]] int target_valence(VH v) const { return mesh_.is_boundary(v) ? 4 : 6; }

  [[nodiscard]] bool flip_keeps_shape(EH e) const {
    // The two new faces must face the same way as the two old ones.
    const HH h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
    const Vec3 a = to_vec(mesh_.point(mesh_.to_vertex_handle(h0)));
    const Vec3 b = to_vec(mesh_.point(mesh_.to_vertex_handle(h1)));
    const Vec3 c = to_vec(mesh_.point(mesh_.to_vertex_handle(mesh_.next_halfedge_handle(h0))));
    const Vec3 d = to_vec(mesh_.point(mesh_.to_vertex_handle(mesh_.next_halfedge_handle(h1))));
    const Vec3 n_old = (a - b).cross(c - b) + (b - a).cross(d - a);
    const Vec3 n1 = (d - c).cross(a - c), n2 = (c - d).cross(b - d);
    const double lo = n_old.norm();
    if (lo <= 0) return false;
    return n1.dot(n_old) > 0.5 * n1.norm() * lo && n2.dot(n_old) > 0.5 * n2.norm() * lo;
  }

  void flip_valence() {
    // Valences, kept up to date through the flips of this pass.
    std::vector<int> valence(mesh_.n_vertices(), 0);
    for (VH v : mesh_.vertices()) valence[static_cast<std::size_t>(v.idx())] = static_cast<int>(mesh_.valence(v));
    for (EH e : mesh_.edges()) {
      if (mesh_.status(e).deleted() || constrained(e) || !mesh_.is_flip_ok(e)) continue;
      const HH h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
      const VH a = mesh_.to_vertex_handle(h0), b = mesh_.to_vertex_handle(h1);
      const VH c = mesh_.to_vertex_handle(mesh_.next_halfedge_handle(h0));
      const VH d = mesh_.to_vertex_handle(mesh_.next_halfedge_handle(h1));
      auto val = [&](VH v) -> int& { return valence[static_cast<std::size_t>(v.idx())]; };
      auto dev = [&](VH v, int delta) {
        const int x = val(v) + delta - target_valence(v);
        return x * x;
      };
      const int before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
      const int after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
      if (after < before && flip_keeps_shape(e)) {
        mesh_.flip(e);
        --val(a);
        --val(b);
        ++val(c);
        ++val(d);
      }
    }
  }

  void relax_and_project() {
    // Each vertex's weight in its neighbours' centroids: the area of its one-ring.
    std::vector<double> area(mesh_.n_vertices(), 0.0);
    for (FH f : mesh_.faces()) {
      const double a = face_normal(mesh_, f).norm();
      for (VH v : mesh_.fv_range(f)) area[static_cast<std::size_t>(v.idx())] += a;
    }
    std::vector<Vec3> target(mesh_.n_vertices());
    for (VH v : mesh_.vertices()) {
      target[static_cast<std::size_t>(v.idx())] = to_vec(mesh_.point(v));
      if (mesh_.status(v).deleted() || on_line(v)) continue;
      Vec3 centroid = Vec3::Zero(), normal = Vec3::Zero();
      double weight = 0.0;
      for (HH h : mesh_.voh_range(v)) {
        // Area-weighted centroid of the one-ring (weights: areas of the faces at each neighbour).
        const VH n = mesh_.to_vertex_handle(h);
        const double w = area[static_cast<std::size_t>(n.idx())];
        centroid += w * to_vec(mesh_.point(n));
        weight += w;
      }
      for (FH f : mesh_.vf_range(v)) normal += face_normal(mesh_, f);
      if (!(weight > 0) || !(normal.norm() > 0)) continue;
      centroid /= weight;
      normal.normalize();
      const Vec3 p = to_vec(mesh_.point(v));
      const Vec3 d = centroid - p;
      target[static_cast<std::size_t>(v.idx())] = p + d - normal * normal.dot(d);
    }
    for (VH v : mesh_.vertices()) {
      if (mesh_.status(v).deleted() || on_line(v)) continue;
      const Vec3 q = bvh_.closest(target[static_cast<std::size_t>(v.idx())]).point;
      // A move that turns a face over would carry the vertex across a seam or fold the surface.
      bool folds = false;
      for (FH f : mesh_.vf_range(v)) {
        const Vec3 before = face_normal(mesh_, f), after = face_normal_with(mesh_, f, v, q);
        if (before.dot(after) <= 0.5 * before.norm() * after.norm()) {
          folds = true;
          break;
        }
      }
      if (!folds) mesh_.set_point(v, to_point(q));
    }
  }

  /// Flips and collapses on the triangles still outside [min_angle, max_angle].
  void angle_pass() {
    const double lo = o_.min_angle * std::numbers::pi / 180.0, hi = o_.max_angle * std::numbers::pi / 180.0;
    for (int pass = 0; pass < 2; ++pass) {
      for (EH e : mesh_.edges()) {
        if (mesh_.status(e).deleted() || constrained(e) || !mesh_.is_flip_ok(e)) continue;
        const FH f0 = mesh_.face_handle(mesh_.halfedge_handle(e, 0)), f1 = mesh_.face_handle(mesh_.halfedge_handle(e, 1));
        const auto [a0, b0] = face_angles(mesh_, f0);
        const auto [a1, b1] = face_angles(mesh_, f1);
        if (std::min(a0, a1) >= lo && std::max(b0, b1) <= hi) continue;
        if (!flip_keeps_shape(e)) continue;
        const double before = std::min(a0, a1);
        mesh_.flip(e);
        const double after = std::min(face_angles(mesh_, f0).first, face_angles(mesh_, f1).first);
        if (after <= before) mesh_.flip(e);  // no better: undo
      }
    }
  }

  const Mesh& in_;
  RemeshOptions o_;
  RemeshReport& report_;
  TriangleBvh bvh_;
  OMesh mesh_;
  double L_ = 1.0;
};

/// Interpolates the input's UVs onto `out`.
///
/// The output's constrained edges cut it into regions; each region takes the
/// input UV chart most of its face centroids are nearest to, so no output
/// triangle mixes charts. A corner takes the UV of its nearest point among
/// that chart's faces, searched from a point nudged towards its face's
/// centroid: on a seam inside one chart (where the input has two UVs for one
/// point) that picks the side the face is on. Corners of one vertex with
/// equal UVs share one UV index.
void transfer_uvs(const Mesh& in, Mesh& out, const std::vector<std::uint64_t>& constrained) {
  Mesh uv_mesh;
  uv_mesh.positions.resize(in.uvs.size());
  uv_mesh.faces = in.uv_faces;
  std::size_t n_charts = 0;
  const std::vector<std::uint32_t> chart_of = face_components(uv_mesh, &n_charts);
  // Regions of the output: faces joined across unconstrained edges.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> half;
  half.reserve(3 * out.faces.size());
  for (std::uint32_t f = 0; f < out.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = out.faces[f][static_cast<std::size_t>(k)], b = out.faces[f][static_cast<std::size_t>((k + 1) % 3)];
      half.emplace_back((std::min(a, b) << 32) | std::max(a, b), f);
    }
  std::sort(half.begin(), half.end());
  std::vector<std::uint32_t> parent(out.faces.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t i = 0; i + 1 < half.size(); ++i) {
    if (half[i].first != half[i + 1].first) continue;
    if (std::binary_search(constrained.begin(), constrained.end(), half[i].first)) continue;
    parent[find(half[i].second)] = find(half[i + 1].second);
  }
  // Each region's chart by majority of its faces' nearest input faces.
  const TriangleBvh all(in);
  std::unordered_map<std::uint32_t, std::unordered_map<std::uint32_t, std::size_t>> votes;
  auto centroid = [&](const Tri& t) { return Vec3((out.positions[t[0]] + out.positions[t[1]] + out.positions[t[2]]) / 3.0); };
  for (std::uint32_t f = 0; f < out.faces.size(); ++f) ++votes[find(f)][chart_of[all.closest(centroid(out.faces[f])).face]];
  std::unordered_map<std::uint32_t, std::uint32_t> region_chart;
  for (const auto& [region, count] : votes) {
    region_chart[region] = std::max_element(count.begin(), count.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
  }
  // Per-chart search structures, built for the charts in use.
  std::vector<std::vector<std::uint32_t>> chart_faces(n_charts);
  for (std::uint32_t f = 0; f < in.faces.size(); ++f) chart_faces[chart_of[f]].push_back(f);
  std::vector<std::unique_ptr<TriangleBvh>> chart_bvh(n_charts);
  auto bvh_of = [&](std::uint32_t c) -> const TriangleBvh& {
    if (!chart_bvh[c]) {
      Mesh m;
      for (std::uint32_t f : chart_faces[c]) {
        const auto base = static_cast<std::uint32_t>(m.positions.size());
        for (int k = 0; k < 3; ++k) m.positions.push_back(in.positions[in.faces[f][static_cast<std::size_t>(k)]]);
        m.faces.push_back({base, base + 1, base + 2});
      }
      chart_bvh[c] = std::make_unique<TriangleBvh>(m);
    }
    return *chart_bvh[c];
  };
  std::map<std::tuple<std::uint32_t, std::uint32_t, double, double>, std::uint32_t> uv_index;
  out.uvs.clear();
  out.uv_faces.clear();
  out.uv_faces.reserve(out.faces.size());
  for (std::uint32_t of = 0; of < out.faces.size(); ++of) {
    const Tri& t = out.faces[of];
    const Vec3 c = centroid(t);
    const std::uint32_t chart = region_chart.at(find(of));
    const TriangleBvh& bvh = bvh_of(chart);
    Tri uvt;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = t[static_cast<std::size_t>(k)];
      const Vec3& p = out.positions[v];
      const std::uint32_t f = chart_faces[chart][bvh.closest(p + 1e-3 * (c - p)).face];
      const Tri& pt = in.faces[f];
      const Vec3 bary = closest_point_on_triangle(p, in.positions[pt[0]], in.positions[pt[1]], in.positions[pt[2]]);
      const Tri& ut = in.uv_faces[f];
      const Vec2 uv = bary[0] * in.uvs[ut[0]] + bary[1] * in.uvs[ut[1]] + bary[2] * in.uvs[ut[2]];
      // Equal up to rounding: the same UV reached through neighbouring input faces.
      const auto key = std::tuple{v, chart, std::round(uv.x() * 1e6), std::round(uv.y() * 1e6)};
      const auto [it, inserted] = uv_index.emplace(key, static_cast<std::uint32_t>(out.uvs.size()));
      if (inserted) out.uvs.push_back(uv);
      uvt[static_cast<std::size_t>(k)] = it->second;
    }
    out.uv_faces.push_back(uvt);
  }
}

}  // namespace

RemeshResult remesh(const Mesh& input, const RemeshOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (input.empty()) throw MeshError("remesh: the input mesh is empty");
  if (options.iterations < 0) throw MeshError("remesh: iterations must not be negative");
  RemeshResult r;
  RemeshReport& rep = r.report;
  rep.vertices_in = input.positions.size();
  rep.faces_in = input.faces.size();
  double L = options.target_edge;
  if (!(L > 0)) {
    const double n = options.target_vertices > 0 ? static_cast<double>(options.target_vertices)
                                                 : options.target_ratio * static_cast<double>(input.positions.size());
    if (!(n >= 4)) throw MeshError("remesh: the target vertex count must be at least 4");
    // Equilateral triangles, two per vertex: area = 2 n (sqrt(3) / 4) L^2.
    L = std::sqrt(2.0 * surface_area(input) / (std::sqrt(3.0) * n));
  }
  if (!(L > 0) || !std::isfinite(L)) throw MeshError("remesh: cannot derive a target edge length (zero area?)");
  rep.target_edge = L;
  Remesher remesher(input, options, rep);
  remesher.run(L);
  r.mesh = remesher.result();
  rep.feature_edges = remesher.feature_edges();
  if (input.has_uvs()) transfer_uvs(input, r.mesh, remesher.constrained_edges());
  r.mesh.texture_path = input.texture_path;
  r.mesh.material_name = input.material_name;
  // Report.
  rep.vertices_out = r.mesh.positions.size();
  rep.faces_out = r.mesh.faces.size();
  rep.min_angle = 180.0;
  std::size_t ok = 0;
  constexpr double kDeg = 180.0 / std::numbers::pi;
  for (const Tri& t : r.mesh.faces) {
    auto [lo, hi] = triangle_angle_range(r.mesh.positions[t[0]], r.mesh.positions[t[1]], r.mesh.positions[t[2]]);
    lo *= kDeg;
    hi *= kDeg;
    rep.min_angle = std::min(rep.min_angle, lo);
    rep.max_angle = std::max(rep.max_angle, hi);
    ok += lo >= options.min_angle;
  }
  rep.fraction_min_angle_ok = r.mesh.faces.empty() ? 0.0 : static_cast<double>(ok) / static_cast<double>(r.mesh.faces.size());
  const EdgeStats es = edge_stats(r.mesh);
  rep.edge_mean = es.mean;
  rep.edge_stddev = es.stddev;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace tempomesh
