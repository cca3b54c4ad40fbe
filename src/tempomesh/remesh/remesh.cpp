#include "tempomesh/remesh/remesh.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/remesh/detail/halfedge.h"
#include "tempomesh/remesh/detail/uv_transfer.h"
#include "tempomesh/spatial/bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <thread>
#include <tuple>

namespace tempomesh {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
using Vertex = HalfedgeMesh::Vertex;
using Face = HalfedgeMesh::Face;
using Halfedge = HalfedgeMesh::Halfedge;

/// Turns by more than this (cosine) between a face's normal before and after
/// an operation are refused: such a move folds the surface or crosses a seam.
constexpr double kMaxTurnCos = 0.5;

/// Whether a face whose unnormalised normal goes from `before` to `after` stays acceptable:
/// not newly degenerate, not turned by more than 60 degrees. Faces already degenerate may
/// only get better.
bool face_turn_ok(const Vec3& before, const Vec3& after, double min_area2) {
  const double la = after.squaredNorm();
  const double lb = before.squaredNorm();
  if (lb <= min_area2) return true;  // already degenerate: anything is at least as good
  if (la <= min_area2) return false;
  const double d = before.dot(after);
  return d > 0 && d * d > kMaxTurnCos * kMaxTurnCos * la * lb;
}

/// A BVH of the input (closest points only, no signs) built on the thread pool
/// while the caller goes on (with one thread: when it is first needed).
class BackgroundBvh {
 public:
  explicit BackgroundBvh(const Mesh& mesh)
      : task_([this, &mesh] { bvh_ = std::make_unique<TriangleBvh>(mesh, /*signs=*/false); }) {}
  BackgroundBvh(const BackgroundBvh&) = delete;
  BackgroundBvh& operator=(const BackgroundBvh&) = delete;
  ~BackgroundBvh() = default;
  /// Waits for the build and frees the tree.
  void release() {
    task_.wait();
    bvh_.reset();
  }
  /// Waits for the build; rethrows what it threw.
  const TriangleBvh& get() {
    task_.wait();
    return *bvh_;
  }

 private:
  std::unique_ptr<TriangleBvh> bvh_;
  BackgroundTask task_;  // last: starts once the members it writes exist
};

template <typename Fn>
void timed(double& seconds, Fn&& fn) {
  const auto start = std::chrono::steady_clock::now();
  fn();
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class Remesher {
 public:
  Remesher(const Mesh& input, const RemeshOptions& o, double L, RemeshReport& report, BackgroundBvh& bvh)
      : in_(input), o_(o), report_(report), bvh_(bvh), m_(input.positions, input.faces) {
    report_.degenerate_faces_dropped = m_.repairs().faces_dropped;
    report_.non_manifold_edges_opened = m_.repairs().non_manifold_edges;
    report_.non_manifold_vertices_split = m_.repairs().vertices_split;
    mark_constraints(L);
  }

  /// The loop at edge length L. With `target_vertices` > 0, L is corrected
  /// after the early rounds so that the vertex count comes out near it.
  void run(double L, std::size_t target_vertices) {
    set_length(L);
    RemeshReport::Phases& t = report_.phases;
    for (int it = 0; it < o_.iterations; ++it) {
      timed(t.split, [&] { split_long(/*project=*/it > 0); });
      timed(t.collapse, [&] {
        collapse_short();
        m_.compact();
      });
      timed(t.flip, [&] { flip_valence(); });
      timed(t.relax, [&] { relax_and_project(); });
      if (target_vertices > 0 && it + 2 < o_.iterations) {
        const double ratio = static_cast<double>(m_.vertex_count()) / static_cast<double>(target_vertices);
        set_length(L_ * std::clamp(std::sqrt(ratio), 0.85, 1.2));
      }
    }
    timed(t.angle, [&] {
      angle_pass();
      for (int round = 0; round < 3 && repair_bad_triangles(); ++round) angle_pass();
      merge_coincident();
      merge_flat();
      m_.compact();
    });
  }

  [[nodiscard]] double length() const { return L_; }

  /// Mean and standard deviation of the edge lengths.
  void edge_stats(double& mean, double& stddev) const {
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    for (const Halfedge h : m_.halfedges()) {
      if (!live(h) || !m_.is_edge_representative(h)) continue;
      const double l = m_.length(h);
      sum += l;
      sum2 += l * l;
      ++n;
    }
    mean = n ? sum / static_cast<double>(n) : 0.0;
    stddev = n ? std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean)) : 0.0;
  }
  [[nodiscard]] Mesh result() const { return m_.to_mesh(); }
  /// For each face of `result()`: the input face it descends from (a search hint, not exact).
  [[nodiscard]] std::vector<std::uint32_t> face_origins() const { return m_.face_origin(); }

  /// Keys (min << 32 | max, output vertex indices) of the constrained edges of `result()`.
  [[nodiscard]] std::vector<std::uint64_t> constrained_edges() const {
    std::vector<std::uint64_t> keys;
    for (const Halfedge h : m_.halfedges()) {
      if (!m_.face_alive(HalfedgeMesh::face(h)) || !m_.is_edge_representative(h) || !m_.is_constrained(h))
        continue;
      const std::uint64_t a = m_.from(h).idx(), b = m_.to(h).idx();
      keys.push_back((std::min(a, b) << 32) | std::max(a, b));
    }
    std::sort(keys.begin(), keys.end());
    return keys;
  }

 private:
  void set_length(double L) {
    L_ = L;
    hi2_ = (4.0 / 3.0 * L) * (4.0 / 3.0 * L);
    lo2_ = (4.0 / 5.0 * L) * (4.0 / 5.0 * L);
    min_area2_ = 1e-24 * L * L * L * L;
    max_error_ = o_.max_collapse_error * L;
    cos_tip_ = o_.feature_angle > 0 ? std::cos(o_.feature_angle * std::numbers::pi / 180.0) : -2.0;
  }

  [[nodiscard]] bool live(Halfedge h) const { return m_.face_alive(HalfedgeMesh::face(h)); }
  [[nodiscard]] Vec3 face_normal(Face f) const {
    const Vec3& a = m_.point(m_.from(HalfedgeMesh::halfedge(f)));
    return (m_.point(m_.from(HalfedgeMesh::halfedge(f, 1))) - a)
        .cross(m_.point(m_.from(HalfedgeMesh::halfedge(f, 2))) - a);
  }

  /// Marks UV seams and sharp features as constrained edges, then the
  /// vertices on them. Where lines meet or end (not exactly two constrained
  /// edges) vertices are locked; where a line turns by more than the feature
  /// angle (the corners of a square's outline) they are pinned: never
  /// smoothed, collapsed along the line only within the error bound. Feature lines shorter
  /// than 2 L in all are dropped: at that resolution they are noise (a
  /// capture's needle triangles), and their ends would lock vertices.
  void mark_constraints(double L) {
    const bool uv = o_.keep_uv_seams && in_.has_uvs();
    const double cos_feature =
        o_.feature_angle > 0 ? std::cos(o_.feature_angle * std::numbers::pi / 180.0) : -2.0;
    const auto& origin = m_.face_origin();
    auto uv_of = [&](Halfedge h) {
      return in_.uv_faces[origin[HalfedgeMesh::face(h).idx()]][HalfedgeMesh::corner(h)];
    };
    std::vector<Halfedge> dihedral;  // feature edges that are not seams
    for (const Halfedge h : m_.halfedges()) {
      const Halfedge o = m_.opp(h);
      if (!o.valid() || o < h) continue;
      const bool seam =
          uv && (uv_of(h) != uv_of(HalfedgeMesh::next(o)) || uv_of(HalfedgeMesh::next(h)) != uv_of(o));
      bool feature = seam;
      if (!feature && cos_feature > -2.0) {
        const Vec3 n0 = face_normal(HalfedgeMesh::face(h)), n1 = face_normal(HalfedgeMesh::face(o));
        const double l = n0.norm() * n1.norm();
        feature = l > 0 && n0.dot(n1) / l < cos_feature;
      }
      if (feature) m_.set_feature(h, true);
      if (feature && !seam) dihedral.push_back(h);
    }
    if (!dihedral.empty()) {
      // Feature lines: edges joined at shared vertices (union-find), with their lengths.
      std::vector<std::uint32_t> parent(m_.vertex_slots());
      std::iota(parent.begin(), parent.end(), 0u);
      auto find = [&](std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
      };
      for (const Halfedge h : dihedral) parent[find(m_.from(h).idx())] = find(m_.to(h).idx());
      std::vector<double> length(m_.vertex_slots(), 0.0);
      for (const Halfedge h : dihedral) length[find(m_.from(h).idx())] += m_.length(h);
      for (const Halfedge h : dihedral) {
        if (length[find(m_.from(h).idx())] < 2.0 * L) {
          m_.set_feature(h, false);
          ++report_.short_features_dropped;
        }
      }
    }
    // dihedral features (not seams, not boundaries)
    IndexedVector<Halfedge, std::uint8_t> soft(m_.halfedge_slots(), 0);
    for (const Halfedge h : dihedral) {
      if (m_.is_feature(h)) soft[h] = 1;
    }
    IndexedVector<Vertex, int> count(m_.vertex_slots(), 0);
    IndexedVector<Vertex, std::uint8_t> hard(m_.vertex_slots(), 0);  // on a seam or boundary
    IndexedVector<Vertex, std::array<Vec3, 2>> dir(m_.vertex_slots(), {Vec3::Zero(), Vec3::Zero()});
    Mesh lines;  // the input's lines as segments (degenerate triangles a, b, b), for projecting line vertices
    IndexedVector<Vertex, std::uint32_t> line_vertex(m_.vertex_slots(), kNone);
    auto line_index = [&](Vertex v) {
      if (line_vertex[v] == kNone) {
        line_vertex[v] = static_cast<std::uint32_t>(lines.positions.size());
        lines.positions.push_back(m_.point(v));
      }
      return line_vertex[v];
    };
    for (const Halfedge h : m_.halfedges()) {
      if (!m_.is_edge_representative(h) || !m_.is_constrained(h)) continue;
      const Vertex a = m_.from(h), b = m_.to(h);
      const Vec3 d = (m_.point(b) - m_.point(a)).normalized();
      if (count[a] < 2) dir[a][static_cast<std::size_t>(count[a])] = d;
      if (count[b] < 2) dir[b][static_cast<std::size_t>(count[b])] = -d;
      ++count[a];
      ++count[b];
      if (!soft[h]) hard[a] = hard[b] = 1;
      const std::uint32_t la = line_index(a), lb = line_index(b);
      lines.faces.push_back({la, lb, lb});
    }
    if (!lines.faces.empty()) line_bvh_ = std::make_unique<TriangleBvh>(lines, /*signs=*/false);
    const double cos_turn = std::cos(std::max(o_.feature_angle, 30.0) * std::numbers::pi / 180.0);
    for (const Vertex v : m_.vertices()) {
      if (count[v] == 0) continue;
      m_.set_on_line(v);
      // The end of a seam stays where it is (else the charts on its two sides
      // would merge). Seams and boundaries are not smoothed: a vertex moved
      // along a jagged seam would cut its corners, and the texture across
      // them. Their vertices, and the ends, junctions and sharp turns of
      // feature lines, move only by collapses within the error bound.
      // Straight on, the two directions are opposite (dot -1); a turn of
      // theta gives -cos(theta).
      if (count[v] == 1 && hard[v])
        m_.set_locked(v);
      else if (hard[v] || count[v] != 2 || -dir[v][0].dot(dir[v][1]) < cos_turn)
        m_.set_pinned(v);
    }
  }

  /// Splits every edge longer than 4/3 L at its midpoint, longest first, until none is left;
  /// with `project`, a free edge's midpoint farther than L / 10 from the input goes onto it where
  /// no face turns over. (The first round's edges are the input's own, their midpoints on it; a
  /// later edge may cut across a curved part two edges wide, a hand or a foot, its midpoint some
  /// 30 mm inside, where the relaxation's face check would keep it.)
  void split_long(bool project) {
    const TriangleBvh* input = project ? &bvh_.get() : nullptr;
    std::vector<std::pair<double, Halfedge>> queue;
    for (int round = 0; round < 8; ++round) {
      queue.clear();
      for (const Halfedge h : m_.halfedges()) {
        if (!live(h) || !m_.is_edge_representative(h)) continue;
        const double l2 = m_.squared_length(h);
        if (l2 > hi2_) queue.emplace_back(l2, h);
      }
      if (queue.empty()) return;
      m_.reserve(queue.size(), 2 * queue.size());
      std::sort(queue.begin(), queue.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      for (const auto& [l2, h] : queue) {
        if (m_.squared_length(h) <= hi2_) continue;  // an earlier split in this round shortened it
        const bool feature = m_.is_feature(h);
        const Vertex v = m_.split(h, 0.5 * (m_.point(m_.from(h)) + m_.point(m_.to(h))));
        if (feature) {
          m_.set_on_line(v);
        } else if (input) {
          const ClosestPoint c = input->closest(m_.point(v), m_.tag(v));
          if (c.distance > 0.1 * L_ && fan_worst_cos(v, c.point) < 2.0) {
            m_.set_point(v, c.point);
            m_.set_tag(v, c.face);
          }
        }
      }
    }
  }

  /// Whether from(h) may be collapsed into to(h).
  [[nodiscard]] bool collapse_ok(Halfedge h) {
    const Vertex v0 = m_.from(h), v1 = m_.to(h);
    if (m_.locked(v0)) return false;
    // A vertex on a line may only slide along it, and a line keeps its ends.
    const bool constrained = m_.is_constrained(h);
    if (m_.on_line(v0) && !constrained) return false;
    if (constrained && !m_.on_line(v1)) return false;
    if (constrained) {
      // A face bounded by constrained edges on all sides is a region of its own (a small UV chart): keep it.
      auto enclosed = [&](Halfedge g) {
        return m_.is_constrained(HalfedgeMesh::next(g)) && m_.is_constrained(HalfedgeMesh::prev(g));
      };
      if (enclosed(h) || (m_.opp(h).valid() && enclosed(m_.opp(h)))) return false;
    }
    const Vec3& p0 = m_.point(v0);
    const Vec3& p1 = m_.point(v1);
    const Face f0 = HalfedgeMesh::face(h);
    const Halfedge o = m_.opp(h);
    const Face f1 = o.valid() ? HalfedgeMesh::face(o) : Face();
    bool ok = true;
    double nearest2 = std::numeric_limits<double>::infinity();
    m_.for_each_outgoing(v0, [&](Halfedge g) {
      if (!ok) return;
      const Vertex x = m_.to(g);
      if (x != v1 && (m_.point(x) - p1).squaredNorm() > hi2_) ok = false;  // no new long edges
      const Face f = HalfedgeMesh::face(g);
      if (f == f0 || f == f1) return;
      const Vec3& px = m_.point(x);
      const Vec3& py = m_.point(m_.from(HalfedgeMesh::prev(g)));
      if (!face_turn_ok((px - p0).cross(py - p0), (px - p1).cross(py - p1), min_area2_)) ok = false;
      // How far the removed point ends up from the surface: a tip cut off shows here.
      const Vec3 w = closest_point_on_triangle(p0, p1, px, py);
      nearest2 = std::min(nearest2, (p0 - (w[0] * p1 + w[1] * px + w[2] * py)).squaredNorm());
      // The far end of a boundary fan has no outgoing edge of its own here.
      if (!m_.opp(HalfedgeMesh::prev(g)).valid() && (py - p1).squaredNorm() > hi2_) ok = false;
    });
    if (!ok) return false;
    double error = std::isfinite(nearest2) ? std::sqrt(nearest2) : 0.0;
    if (constrained) {
      // Sliding along its lines: each line now runs from v0's other neighbour on it straight to v1.
      m_.for_each_outgoing(v0, [&](Halfedge g) {
        auto line_error = [&](Vertex w) {
          if (w == v1) return;
          const Vec3& pw = m_.point(w);
          const double t =
              std::clamp((p0 - pw).dot(p1 - pw) / std::max((p1 - pw).squaredNorm(), 1e-300), 0.0, 1.0);
          error = std::max(error, (p0 - (pw + t * (p1 - pw))).norm());
        };
        if (m_.is_constrained(g)) line_error(m_.to(g));
        if (m_.is_boundary_halfedge(HalfedgeMesh::prev(g))) line_error(m_.from(HalfedgeMesh::prev(g)));
      });
    }
    // Errors add up over the collapses of one pass: v0 may stand for points it absorbed earlier.
    collapse_error_ = error + (error_.empty() ? 0.0 : error_[v0]);
    if (collapse_error_ > max_error_) return false;
    return m_.collapse_is_topologically_ok(h);
  }

  /// Collapses h after `collapse_ok(h)`, carrying the error bound over to the kept vertex.
  void collapse_checked(Halfedge h) {
    const Vertex v1 = m_.to(h);
    m_.collapse(h);
    if (!error_.empty()) error_[v1] = std::max(error_[v1], collapse_error_);
  }

  /// Collapses edges shorter than 4/5 L, shortest first, into the endpoint the checks allow.
  void collapse_short() {
    std::vector<std::pair<double, Halfedge>> queue;
    for (const Halfedge h : m_.halfedges()) {
      if (!live(h) || !m_.is_edge_representative(h)) continue;
      const double l2 = m_.squared_length(h);
      if (l2 < lo2_) queue.emplace_back(l2, h);
    }
    std::sort(queue.begin(), queue.end());
    error_.assign(m_.vertex_slots(), 0.0);
    for (const auto& [l2, h] : queue) {
      if (!live(h) || m_.squared_length(h) >= lo2_) continue;
      const Halfedge o = m_.opp(h);
      // Remove the endpoint with fewer constraints first.
      Halfedge first = h, second = o;
      if (o.valid() && (m_.on_line(m_.from(h)) > m_.on_line(m_.to(h)))) std::swap(first, second);
      if (collapse_ok(first))
        collapse_checked(first);
      else if (second.valid() && collapse_ok(second))
        collapse_checked(second);
    }
    error_.clear();  // vertices are projected back onto the input before the next pass
  }

  /// Whether flipping h's edge keeps both new faces facing the way the old ones did.
  [[nodiscard]] bool flip_keeps_shape(Halfedge h) const {
    const Halfedge o = m_.opp(h);
    const Vec3& a = m_.point(m_.from(h));
    const Vec3& b = m_.point(m_.to(h));
    const Vec3& c = m_.point(m_.from(HalfedgeMesh::prev(h)));
    const Vec3& d = m_.point(m_.from(HalfedgeMesh::prev(o)));
    const Vec3 n_old = (b - a).cross(c - a) + (a - b).cross(d - b);
    const Vec3 n1 = (c - d).cross(a - d), n2 = (d - c).cross(b - c);
    return face_turn_ok(n_old, n1, min_area2_) && face_turn_ok(n_old, n2, min_area2_) &&
           n1.squaredNorm() > min_area2_ && n2.squaredNorm() > min_area2_;
  }

  void flip_valence() {
    IndexedVector<Vertex, int> valence(m_.vertex_slots());
    for (const Vertex v : m_.vertices()) valence[v] = m_.vertex_alive(v) ? m_.valence(v) : 0;
    auto target = [&](Vertex v) { return m_.is_boundary_vertex(v) ? 4 : 6; };
    for (const Halfedge h : m_.halfedges()) {
      const Halfedge o = m_.opp(h);
      if (!o.valid() || o < h || !live(h) || m_.is_feature(h)) continue;
      const Vertex a = m_.from(h), b = m_.to(h), c = m_.from(HalfedgeMesh::prev(h)),
                   d = m_.from(HalfedgeMesh::prev(o));
      auto dev = [&](Vertex v, int delta) {
        const int x = valence[v] + delta - target(v);
        return x * x;
      };
      const int before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
      const int after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
      if (after >= before || valence[a] <= 3 || valence[b] <= 3 || c == d) continue;
      if (!flip_keeps_shape(h) || m_.find_halfedge(c, d).valid()) continue;
      m_.flip(h);
      --valence[a];
      --valence[b];
      ++valence[c];
      ++valence[d];
    }
  }

  /// Area-weighted tangential relaxation of the free vertices, then projection
  /// onto the input; a move that would turn a face over is dropped. All
  /// vertices move at once (from the old positions), in parallel.
  void relax_and_project() {
    const std::size_t nf = m_.face_slots(), nv = m_.vertex_slots();
    normal_.resize(nf);
    parallel_for(nf, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const Face f(static_cast<std::uint32_t>(i));
        normal_[f] = face_normal(f);
      }
    });
    area_.resize(nv);
    parallel_for(nv, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const Vertex v(static_cast<std::uint32_t>(i));
        double a = 0.0;
        m_.for_each_outgoing(v, [&](Halfedge h) { a += normal_[HalfedgeMesh::face(h)].norm(); });
        area_[v] = a;
      }
    });
    const TriangleBvh& bvh = bvh_.get();
    moved_.vector().assign(m_.points().begin(), m_.points().end());
    hint_.resize(nv);
    for (const Vertex v : m_.vertices()) hint_[v] = m_.tag(v);
    parallel_for(
        nv,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) {
            const Vertex v(static_cast<std::uint32_t>(i));
            if (m_.pinned(v)) continue;
            const Vec3& p = m_.point(v);
            ClosestPoint c;
            if (m_.on_line(v)) {
              // Along its line: towards the midpoint of its two line neighbours, back onto the input's lines.
              if (!line_target(v, c)) continue;
            } else {
              Vec3 centroid = Vec3::Zero(), normal = Vec3::Zero();
              double weight = 0.0;
              m_.for_each_outgoing(v, [&](Halfedge h) {
                const Vertex n = m_.to(h);
                centroid += area_[n] * m_.point(n);
                weight += area_[n];
                normal += normal_[HalfedgeMesh::face(h)];
              });
              if (!(weight > 0) || !(normal.squaredNorm() > 0)) continue;
              normal.normalize();
              // A tip (a face turned far from the mean normal) stays: relaxing it would wear it down.
              bool tip = false;
              m_.for_each_outgoing(v, [&](Halfedge h) {
                const Vec3& fn = normal_[HalfedgeMesh::face(h)];
                tip = tip || fn.dot(normal) < cos_tip_ * fn.norm();
              });
              if (tip) continue;
              const Vec3 d = centroid / weight - p;
              c = bvh.closest(p + d - normal * normal.dot(d), m_.tag(v));
            }
            const Vec3& q = c.point;
            bool ok = true;
            m_.for_each_outgoing(v, [&](Halfedge h) {
              const Vec3& x = m_.point(m_.to(h));
              const Vec3& y = m_.point(m_.from(HalfedgeMesh::prev(h)));
              ok = ok && face_turn_ok(normal_[HalfedgeMesh::face(h)], (x - q).cross(y - q), min_area2_);
            });
            if (ok) {
              moved_[v] = q;
              hint_[v] = c.face;
            }
          }
        },
        2048);
    for (const Vertex v : m_.vertices()) {
      m_.set_point(v, moved_[v]);
      m_.set_tag(v, hint_[v]);  // the input face each vertex lies on: the next query's first guess
    }
  }

  [[nodiscard]] bool bad_face(Face f, double cos_lo, double cos_hi) const {
    const auto [smallest, largest] = triangle_cos_range(m_.point(m_.from(HalfedgeMesh::halfedge(f))),
                                                        m_.point(m_.from(HalfedgeMesh::halfedge(f, 1))),
                                                        m_.point(m_.from(HalfedgeMesh::halfedge(f, 2))));
    return smallest > cos_lo || largest < cos_hi;
  }

  /// The midpoint of line vertex v's two line neighbours, projected onto the
  /// input's lines; false when v has not exactly two line neighbours.
  [[nodiscard]] bool line_target(Vertex v, ClosestPoint& c) const {
    Vertex ends[2];
    int n = 0;
    m_.for_each_outgoing(v, [&](Halfedge h) {
      if (m_.is_constrained(h) && n < 2) ends[n++] = m_.to(h);
      const Halfedge pr = HalfedgeMesh::prev(h);
      if (m_.is_boundary_halfedge(pr) && n < 2) ends[n++] = m_.from(pr);
    });
    if (n != 2 || !line_bvh_) return false;
    c = line_bvh_->closest(0.5 * (m_.point(ends[0]) + m_.point(ends[1])));
    c.face = m_.tag(v);  // the hint stays an input face
    return true;
  }

  /// Cosine of the smallest angle over v's faces with v placed at q (the
  /// larger, the worse); 2 when a face would turn over or degenerate.
  [[nodiscard]] double fan_worst_cos(Vertex v, const Vec3& q) const {
    const Vec3& p = m_.point(v);
    double worst = -1.0;
    bool ok = true;
    m_.for_each_outgoing(v, [&](Halfedge h) {
      const Vec3& x = m_.point(m_.to(h));
      const Vec3& y = m_.point(m_.from(HalfedgeMesh::prev(h)));
      ok = ok && face_turn_ok((x - p).cross(y - p), (x - q).cross(y - q), min_area2_);
      worst = std::max(worst, triangle_cos_range(q, x, y).first);
    });
    return ok ? worst : 2.0;
  }

  /// Moves v where its faces' smallest angle is largest, among a few
  /// candidates on the input surface: the tangential centroid of its
  /// neighbours and, for each of its faces, the apex that would make that
  /// face equilateral (along its line, for a line vertex: the midpoint of its
  /// line neighbours). Only an improvement is kept. Gauss-Seidel.
  void smooth_vertex(Vertex v, const TriangleBvh& bvh) {
    if (m_.pinned(v)) return;
    const Vec3 p = m_.point(v);
    double best = fan_worst_cos(v, p);
    ClosestPoint chosen;
    bool moved = false;
    auto consider = [&](const ClosestPoint& c) {
      const double w = fan_worst_cos(v, c.point);
      if (w < best - 1e-9) {
        best = w;
        chosen = c;
        moved = true;
      }
    };
    if (m_.on_line(v)) {
      ClosestPoint c;
      if (line_target(v, c)) consider(c);
    } else {
      Vec3 centroid = Vec3::Zero(), normal = Vec3::Zero();
      int n = 0;
      m_.for_each_outgoing(v, [&](Halfedge h) {
        centroid += m_.point(m_.to(h));
        ++n;
        normal += face_normal(HalfedgeMesh::face(h));
      });
      if (n == 0 || !(normal.squaredNorm() > 0)) return;
      normal.normalize();
      const Vec3 d = centroid / n - p;
      consider(bvh.closest(p + d - normal * normal.dot(d), m_.tag(v)));
      m_.for_each_outgoing(v, [&](Halfedge h) {
        const Vec3& x = m_.point(m_.to(h));
        const Vec3& y = m_.point(m_.from(HalfedgeMesh::prev(h)));
        const Vec3 mid = 0.5 * (x + y), side = y - x;
        Vec3 up = (p - mid) - side * (side.dot(p - mid) / side.squaredNorm());  // towards v, across x-y
        if (!(up.squaredNorm() > 0)) return;
        consider(bvh.closest(mid + up.normalized() * (std::sqrt(3.0) / 2.0 * side.norm()), m_.tag(v)));
      });
    }
    if (!moved) return;
    m_.set_point(v, chosen.point);
    m_.set_tag(v, chosen.face);
  }

  /// One round on the triangles still outside the angle bounds: needles lose
  /// their short edge (a checked collapse), then the corners of what is left
  /// are smoothed. Returns whether any bad triangle was found.
  bool repair_bad_triangles() {
    const double cos_lo = std::cos(o_.min_angle * std::numbers::pi / 180.0),
                 cos_hi = std::cos(o_.max_angle * std::numbers::pi / 180.0);
    std::vector<Face> bad;
    for (const Face f : m_.faces()) {
      if (m_.face_alive(f) && bad_face(f, cos_lo, cos_hi)) bad.push_back(f);
    }
    if (bad.empty()) return false;
    for (const Face f : bad) {
      if (!m_.face_alive(f)) continue;
      // A needle: one side much shorter than the two others.
      std::uint32_t s = 0;  // the corner of the shortest side
      double l[3];
      for (std::uint32_t k = 0; k < 3; ++k) l[k] = m_.squared_length(HalfedgeMesh::halfedge(f, k));
      for (std::uint32_t k = 1; k < 3; ++k) {
        if (l[k] < l[s]) s = k;
      }
      const double ls = l[s], lmid = std::min(l[(s + 1) % 3], l[(s + 2) % 3]);
      if (ls > 0.25 * lmid) continue;  // shorter than half the next side
      const Halfedge shortest = HalfedgeMesh::halfedge(f, s);
      const Halfedge o = m_.opp(shortest);
      if (collapse_ok(shortest))
        collapse_checked(shortest);
      else if (o.valid() && collapse_ok(o))
        collapse_checked(o);
    }
    const TriangleBvh& bvh = bvh_.get();
    for (int pass = 0; pass < 2; ++pass) {
      for (const Face f : bad) {
        if (!m_.face_alive(f)) continue;
        for (std::uint32_t k = 0; k < 3; ++k) smooth_vertex(m_.from(HalfedgeMesh::halfedge(f, k)), bvh);
      }
    }
    return true;
  }

  /// A key frame must hold no degenerate triangle. Two vertices at one point
  /// (the ends of a zero-length edge, as where an input's cracked seam lines
  /// meet) make both faces of that edge degenerate, and the collapse rules for
  /// lines and corners keep them apart; merging them moves no point and bends
  /// no line, so only the topology (the link condition) is checked here.
  void merge_coincident() {
    const double tiny2 = 1e-18 * L_ * L_;
    for (const Halfedge h : m_.halfedges()) {
      if (!live(h) || m_.squared_length(h) > tiny2) continue;
      const Halfedge o = m_.opp(h);
      if (m_.collapse_is_topologically_ok(h))
        m_.collapse(h);
      else if (o.valid() && live(o) && m_.collapse_is_topologically_ok(o))
        m_.collapse(o);
    }
  }

  /// A flat triangle (a cap: one corner on its opposite side), as left
  /// between two constrained lines that run along one straight line (a
  /// capture's zero-width UV strip) or enclosed by constraints: the line and
  /// chart rules keep it, and no flip helps. Its long side is split at the
  /// middle corner's foot and the new vertex merged into that corner: no point
  /// moves by more than the face's height (at most a thousandth of L), and the
  /// two lines meet there and run on as one.
  void merge_flat() {
    for (int round = 0; round < 4 && merge_flat_round(1e-3 * L_); ++round) {
    }
  }

  /// One pass of `merge_flat` over the faces there are now; returns whether anything changed.
  bool merge_flat_round(double tol) {
    bool merged = false;
    const std::size_t nf = m_.face_slots();
    for (std::size_t i = 0; i < nf; ++i) {
      const Face f(static_cast<std::uint32_t>(i));
      if (!m_.face_alive(f)) continue;
      double l2[3];
      std::uint32_t k = 0;  // the longest side: halfedge k runs from corner k to corner k + 1
      for (std::uint32_t j = 0; j < 3; ++j) {
        l2[j] = m_.squared_length(HalfedgeMesh::halfedge(f, j));
        if (l2[j] > l2[k]) k = j;
      }
      if (!(l2[k] > 0) || face_normal(f).norm() > tol * std::sqrt(l2[k])) continue;  // height > tol
      const Halfedge side = HalfedgeMesh::halfedge(f, k);
      const Vertex apex = m_.from(HalfedgeMesh::halfedge(f, (k + 2) % 3));
      const Halfedge o = m_.opp(side);
      // Merging the new vertex into the apex needs the apex and the far corner not to be neighbours yet.
      if (o.valid() && m_.find_halfedge(apex, m_.from(HalfedgeMesh::prev(o))).valid()) continue;
      const Vec3& a = m_.point(m_.from(side));
      const Vec3 d = m_.point(m_.to(side)) - a;
      const double t = std::clamp((m_.point(apex) - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      const bool feature = m_.is_feature(side);
      const Vertex w = m_.split(side, a + t * d);
      if (feature) m_.set_on_line(w);
      const Halfedge g = m_.find_halfedge(w, apex);
      if (g.valid() && m_.collapse_is_topologically_ok(g)) {
        m_.collapse(g);
        merged = true;
      }
    }
    return merged;
  }

  /// Flips on the triangles still outside [min_angle, max_angle], kept where
  /// they raise the smaller of the two faces' minimum angles.
  void angle_pass() {
    const double cos_lo = std::cos(o_.min_angle * std::numbers::pi / 180.0),
                 cos_hi = std::cos(o_.max_angle * std::numbers::pi / 180.0);
    auto cos_range = [&](Vertex a, Vertex b, Vertex c) {
      return triangle_cos_range(m_.point(a), m_.point(b), m_.point(c));
    };
    auto bad = [&](std::pair<double, double> r) { return r.first > cos_lo || r.second < cos_hi; };
    const std::size_t nf = m_.face_slots();
    IndexedVector<Face, std::pair<double, double>> range(nf);
    parallel_for(nf, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const Face f(static_cast<std::uint32_t>(i));
        range[f] = m_.face_alive(f) ? cos_range(m_.from(HalfedgeMesh::halfedge(f, 0)),
                                                m_.from(HalfedgeMesh::halfedge(f, 1)),
                                                m_.from(HalfedgeMesh::halfedge(f, 2)))
                                    : std::pair{0.0, 0.0};
      }
    });
    for (int pass = 0; pass < 2; ++pass) {
      for (const Halfedge h : m_.halfedges()) {
        const Halfedge o = m_.opp(h);
        if (!o.valid() || o < h || !live(h) || m_.is_feature(h)) continue;
        const Face f0 = HalfedgeMesh::face(h), f1 = HalfedgeMesh::face(o);
        if (!bad(range[f0]) && !bad(range[f1])) continue;
        if (!flip_keeps_shape(h) || !m_.flip_is_topologically_ok(h)) continue;
        const Vertex a = m_.from(h), b = m_.to(h), c = m_.from(HalfedgeMesh::prev(h)),
                     d = m_.from(HalfedgeMesh::prev(o));
        const auto r0 = cos_range(d, c, a), r1 = cos_range(c, d, b);  // the faces after the flip
        if (std::max(r0.first, r1.first) >= std::max(range[f0].first, range[f1].first))
          continue;  // smallest angle not raised
        m_.flip(h);
        range[f0] = r0;
        range[f1] = r1;
      }
    }
  }

  const Mesh& in_;
  RemeshOptions o_;
  RemeshReport& report_;
  BackgroundBvh& bvh_;
  HalfedgeMesh m_;
  std::unique_ptr<TriangleBvh> line_bvh_;  // the input's constrained edges
  double L_ = 1.0, hi2_ = 0.0, lo2_ = 0.0, min_area2_ = 0.0, max_error_ = 0.0, collapse_error_ = 0.0,
         cos_tip_ = -2.0;
  IndexedVector<Vertex, double>
      error_;  // per vertex, during a collapse pass: how far the points it absorbed may lie from the surface
  IndexedVector<Face, Vec3> normal_;
  IndexedVector<Vertex, Vec3> moved_;
  IndexedVector<Vertex, std::uint32_t> hint_;  // an input face near each vertex
  IndexedVector<Vertex, double> area_;
};

/// Copies `input` into `out` without the faces of components whose area is
/// at most `min_area`; returns how many faces went (0: `out` is left empty).
std::size_t drop_small_components(const Mesh& input, double min_area, Mesh& out) {
  std::size_t count = 0;
  const std::vector<std::uint32_t> comp = face_components(input, &count);
  std::vector<double> area(count, 0.0);
  for (std::size_t f = 0; f < input.faces.size(); ++f) {
    const Tri& t = input.faces[f];
    const Vec3& p = input.positions[t[0]];
    area[comp[f]] += 0.5 * (input.positions[t[1]] - p).cross(input.positions[t[2]] - p).norm();
  }
  std::size_t dropped = 0;
  for (std::size_t f = 0; f < input.faces.size(); ++f) dropped += area[comp[f]] <= min_area;
  if (dropped == 0) return 0;
  out = input;
  out.faces.clear();
  out.uv_faces.clear();
  out.normal_faces.clear();
  for (std::size_t f = 0; f < input.faces.size(); ++f) {
    if (area[comp[f]] <= min_area) continue;
    out.faces.push_back(input.faces[f]);
    if (input.has_uvs()) out.uv_faces.push_back(input.uv_faces[f]);
    if (!input.normal_faces.empty()) out.normal_faces.push_back(input.normal_faces[f]);
  }
  return dropped;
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
    const double n = options.target_vertices > 0
                         ? static_cast<double>(options.target_vertices)
                         : options.target_ratio * static_cast<double>(input.positions.size());
    if (!(n >= 4)) throw MeshError("remesh: the target vertex count must be at least 4");
    // Equilateral triangles, two per vertex: area = 2 n (sqrt(3) / 4) L^2.
    L = std::sqrt(2.0 * surface_area(input) / (std::sqrt(3.0) * n));
  }
  if (!(L > 0) || !std::isfinite(L))
    throw MeshError("remesh: cannot derive a target edge length (zero area?)");
  {
    // Refused with an estimate before anything is allocated (about 450 bytes
    // per output vertex, measured at 50k and 200k vertices).
    const double estimate = 2.0 * surface_area(input) / (std::sqrt(3.0) * L * L);
    if (!(estimate <= kMaxRemeshVertices))
      throw MeshError(
          fmt::format("remesh: edge length {:.4g} would make about {:.3g} vertices (about {:.3g} GB); "
                      "at most {:.0e}",
                      L, estimate, estimate * 450e-9, kMaxRemeshVertices));
  }
  // Components smaller than one target triangle (capture debris: a loose sliver a
  // few millimetres long) are below the output's resolution, have no reliable
  // normals to track by, and are dropped.
  Mesh cleaned;
  const std::size_t debris = drop_small_components(input, std::sqrt(3.0) / 4.0 * L * L, cleaned);
  if (debris == input.faces.size()) throw MeshError("remesh: the input is smaller than one target triangle");
  const Mesh& src = debris > 0 ? cleaned : input;
  // The input's BVH is built on a second thread while the half-edge mesh is
  // set up and the first split and collapse run; projection waits for it.
  BackgroundBvh bvh(src);
  std::unique_ptr<Remesher> remesher;
  timed(rep.phases.setup, [&] { remesher = std::make_unique<Remesher>(src, options, L, rep, bvh); });
  // An explicit edge length is kept as given; a vertex target steers the length.
  const std::size_t target_n =
      options.target_edge > 0 ? 0
      : options.target_vertices > 0
          ? options.target_vertices
          : static_cast<std::size_t>(options.target_ratio * static_cast<double>(src.positions.size()));
  remesher->run(L, target_n);
  rep.target_edge = remesher->length();
  r.mesh = remesher->result();
  const std::vector<std::uint64_t> constrained = remesher->constrained_edges();
  rep.feature_edges = constrained.size();
  remesher->edge_stats(rep.edge_mean, rep.edge_stddev);
  const std::vector<std::uint32_t> origin =
      src.has_uvs() ? remesher->face_origins() : std::vector<std::uint32_t>{};
  remesher.reset();  // its half-edge mesh and caches are not needed any more: keep the peak low
  if (src.has_uvs())
    timed(rep.phases.uv,
          [&] { detail::transfer_uvs(src, bvh.get(), r.mesh, constrained, origin, options.keep_uv_seams); });
  bvh.release();
  r.mesh.texture_path = input.texture_path;
  r.mesh.material_name = input.material_name;
  rep.small_component_faces_dropped = debris;
  // Report.
  rep.vertices_out = r.mesh.positions.size();
  rep.faces_out = r.mesh.faces.size();
  rep.min_angle = 180.0;
  std::size_t ok = 0;
  constexpr double kDeg = 180.0 / std::numbers::pi;
  for (const Tri& t : r.mesh.faces) {
    auto [lo, hi] =
        triangle_angle_range(r.mesh.positions[t[0]], r.mesh.positions[t[1]], r.mesh.positions[t[2]]);
    lo *= kDeg;
    hi *= kDeg;
    rep.min_angle = std::min(rep.min_angle, lo);
    rep.max_angle = std::max(rep.max_angle, hi);
    ok += lo >= options.min_angle;
  }
  rep.fraction_min_angle_ok =
      r.mesh.faces.empty() ? 0.0 : static_cast<double>(ok) / static_cast<double>(r.mesh.faces.size());
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace tempomesh
