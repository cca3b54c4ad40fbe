#include "tempomesh/codec/key_coder.h"

#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/codec/detail/coder.h"
#include "tempomesh/core/error.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace tempomesh::codec {
namespace {

// Gate symbols: what lies across an open edge of the decoded region.
enum : unsigned { kBoundary = 0, kNew = 1, kNext = 2, kPrev = 3, kOther = 4 };
// UV corner symbols.
enum : unsigned { kUvRef = 0, kUvList = 1, kUvNew = 2, kUvExplicit = 3 };
// UV corner roles (model contexts).
enum : unsigned { kRoleGate = 0, kRoleApexOld = 1, kRoleApexNew = 2, kRoleSeed = 3 };

struct KeyModels {
  std::array<SymbolModel<3>, 6> gate;  // context: the previous gate symbol (5: none)
  BitModel seed_new;
  UintModel other_vertex, seed_vertex;
  std::array<IntModel, 3> pos_parallelogram, pos_seed;
  std::array<SymbolModel<2>, 4> uv_corner;
  UintModel uv_list, uv_explicit;
  std::array<IntModel, 2> uv_parallelogram, uv_mean, uv_seed;
};

/// The front of the decoded region: every decoded half-edge, per vertex lists
/// of outgoing and incoming ones, and a FIFO of those still open.
class Front {
 public:
  struct HalfEdge {
    std::uint32_t from, to, face;
    std::uint32_t next_out, next_in;
    std::uint8_t corner;
    std::uint8_t state;  // 0 open, 1 matched with its twin, 2 boundary
  };

  void reserve(std::size_t vertices, std::size_t faces) {
    he_.reserve(3 * faces);
    queue_.reserve(3 * faces);
    head_out_.reserve(vertices);
    head_in_.reserve(vertices);
  }
  void add_vertex() {
    head_out_.push_back(kNone);
    head_in_.push_back(kNone);
  }
  void add_face(std::uint32_t f, const Tri& t) {
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      std::uint32_t twin = kNone;
      for (std::uint32_t e = head_out_[b]; e != kNone; e = he_[e].next_out)
        if (he_[e].to == a && he_[e].state == 0) {
          twin = e;
          break;
        }
      const auto id = static_cast<std::uint32_t>(he_.size());
      he_.push_back(
          {a, b, f, head_out_[a], head_in_[b], k, static_cast<std::uint8_t>(twin == kNone ? 0 : 1)});
      head_out_[a] = id;
      head_in_[b] = id;
      if (twin != kNone)
        he_[twin].state = 1;
      else
        queue_.push_back(id);
    }
  }
  /// The oldest open half-edge, or kNone.
  std::uint32_t gate() {
    while (qpos_ < queue_.size()) {
      const std::uint32_t e = queue_[qpos_];
      if (he_[e].state == 0) return e;
      ++qpos_;
    }
    return kNone;
  }
  [[nodiscard]] const HalfEdge& edge(std::uint32_t e) const { return he_[e]; }
  void set_boundary(std::uint32_t e) { he_[e].state = 2; }
  /// The vertex after `v` on the front (target of an open half-edge out of v), not `u`.
  [[nodiscard]] std::uint32_t next_of(std::uint32_t v, std::uint32_t u) const {
    for (std::uint32_t e = head_out_[v]; e != kNone; e = he_[e].next_out)
      if (he_[e].state == 0 && he_[e].to != u) return he_[e].to;
    return kNone;
  }
  /// The vertex before `u` on the front (source of an open half-edge into u), not `v`.
  [[nodiscard]] std::uint32_t prev_of(std::uint32_t u, std::uint32_t v) const {
    for (std::uint32_t e = head_in_[u]; e != kNone; e = he_[e].next_in)
      if (he_[e].state == 0 && he_[e].from != v) return he_[e].from;
    return kNone;
  }

 private:
  std::vector<HalfEdge> he_;
  std::vector<std::uint32_t> head_out_, head_in_, queue_;
  std::size_t qpos_ = 0;
};

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) { return (std::uint64_t{a} << 32) | b; }

/// Per vertex, the UVs its corners used, in first-use order (singly linked
/// lists in one pool: most vertices have one, seam vertices a few).
class UvLists {
 public:
  void reserve(std::size_t vertices) {
    head_.reserve(vertices);
    tail_.reserve(vertices);
    node_.reserve(vertices + vertices / 2);
  }
  void add_vertex() {
    head_.push_back(kNone);
    tail_.push_back(kNone);
  }
  /// Position of `id` in the vertex's list, or kNone.
  [[nodiscard]] std::uint32_t find(std::uint32_t v, std::uint32_t id) const {
    std::uint32_t i = 0;
    for (std::uint32_t n = head_[v]; n != kNone; n = node_[n].next, ++i)
      if (node_[n].uv == id) return i;
    return kNone;
  }
  /// Entry `index` of the vertex's list, or kNone.
  [[nodiscard]] std::uint32_t at(std::uint32_t v, std::uint32_t index) const {
    for (std::uint32_t n = head_[v]; n != kNone; n = node_[n].next, --index)
      if (index == 0) return node_[n].uv;
    return kNone;
  }
  void push(std::uint32_t v, std::uint32_t id) {
    const auto n = static_cast<std::uint32_t>(node_.size());
    node_.push_back({id, kNone});
    if (tail_[v] == kNone)
      head_[v] = n;
    else
      node_[tail_[v]].next = n;
    tail_[v] = n;
  }

 private:
  struct Node {
    std::uint32_t uv, next;
  };
  std::vector<std::uint32_t> head_, tail_;
  std::vector<Node> node_;
};

/// The key-frame traversal, shared by encoder (Encode = true: decisions come
/// from `src`) and decoder (decisions come from the stream).
template <bool Encode>
class KeyCoder {
 public:
  KeyCoder(Coder<Encode>& c, std::uint32_t n, std::uint32_t m, std::uint32_t nuv, std::string what)
      : c_(c), n_(n), m_(m), nuv_(nuv), what_(std::move(what)) {
    front_.reserve(n, m);
    out_.positions.reserve(n);
    out_.faces.reserve(m);
    out_.uvs.reserve(nuv);
    if (nuv > 0) out_.uv_faces.reserve(m);
    vertex_uvs_.reserve(n);
  }

  // Encoder inputs.
  const Mesh* src = nullptr;
  std::vector<IVec3> q;   // quantized input positions
  std::vector<IVec2> qu;  // quantized input UVs

  void run() {
    if constexpr (Encode) prepare();
    unsigned prev_sym = 5;
    std::size_t seed_ptr = 0;
    while (out_.faces.size() < m_) {
      const std::uint32_t e = front_.gate();
      if (e == kNone) {
        seed(seed_ptr);
        prev_sym = 5;
        continue;
      }
      const Front::HalfEdge g = front_.edge(e);
      const std::uint32_t u = g.from, v = g.to;
      const Tri& gf = out_.faces[g.face];
      const std::uint32_t c = gf[(g.corner + 2) % 3];
      const std::uint32_t next = front_.next_of(v, u), prev = front_.prev_of(u, v);

      unsigned sym = 0;
      std::uint32_t w = kNone, h = kNone, wo = kNone;
      std::array<std::uint32_t, 3> h_uv{};
      if constexpr (Encode) {
        h = find_face(order_[v], order_[u]);
        if (h == kNone) {
          sym = kBoundary;
        } else {
          const Tri& t = src->faces[h];
          int k = 0;
          while (t[static_cast<std::size_t>(k)] != order_[v]) ++k;
          wo = t[static_cast<std::size_t>((k + 2) % 3)];
          if (!src->uv_faces.empty()) {
            const Tri& tu = src->uv_faces[h];
            h_uv = {tu[static_cast<std::size_t>(k)], tu[static_cast<std::size_t>((k + 1) % 3)],
                    tu[static_cast<std::size_t>((k + 2) % 3)]};
          }
          w = coded_[wo];
          sym = w == kNone ? kNew : w == next ? kNext : w == prev ? kPrev : kOther;
        }
      }
      c_.symbol(models_.gate[prev_sym], sym);
      if (sym > kOther) fail("gate symbol out of range");
      prev_sym = sym;
      if (sym == kBoundary) {
        front_.set_boundary(e);
        continue;
      }
      if (sym == kNew) {
        const IVec3& pu = out_.positions[u];
        const IVec3& pv = out_.positions[v];
        const IVec3& pc = out_.positions[c];
        std::array<std::int64_t, 3> pred{};
        for (int a = 0; a < 3; ++a) {
          const auto i = static_cast<std::size_t>(a);
          pred[i] = std::int64_t{pu[i]} + pv[i] - pc[i];
        }
        w = new_vertex(wo, pred, models_.pos_parallelogram);
      } else if (sym == kNext || sym == kPrev) {
        w = sym == kNext ? next : prev;
        if (w == kNone) fail("no front vertex where the stream refers to one");
      } else if (sym == kOther) {
        std::uint32_t back = 0;
        if constexpr (Encode) back = static_cast<std::uint32_t>(out_.positions.size() - 1 - w);
        c_.uint(models_.other_vertex, back);
        if (back >= out_.positions.size()) fail("vertex reference out of range");
        w = static_cast<std::uint32_t>(out_.positions.size() - 1 - back);
      }
      if (w == u || w == v) fail("face repeats a vertex");
      const auto f = static_cast<std::uint32_t>(out_.faces.size());
      out_.faces.push_back({v, u, w});
      if constexpr (Encode) done_[h] = 1;
      if (nuv_ > 0) {
        const Tri& guv = out_.uv_faces[g.face];
        const std::uint32_t uv_gv = guv[(g.corner + 1) % 3], uv_gu = guv[g.corner],
                            uv_gc = guv[(g.corner + 2) % 3];
        unsigned s_v = 0, s_u = 0;
        const std::uint32_t a = corner_uv(v, h_uv[0], kRoleGate, uv_gv, last_uv_, models_.uv_seed, &s_v);
        const std::uint32_t b = corner_uv(u, h_uv[1], kRoleGate, uv_gu, last_uv_, models_.uv_seed, &s_u);
        std::array<std::int64_t, 2> pred{};
        const bool same_chart = s_v == kUvRef && s_u == kUvRef;
        if (!same_chart || !uv_from_geometry(u, v, w, out_.uvs[b], out_.uvs[a], out_.uvs[uv_gc], pred))
          for (int i = 0; i < 2; ++i) {
            const auto k = static_cast<std::size_t>(i);
            const std::int64_t sum = std::int64_t{out_.uvs[a][k]} + out_.uvs[b][k];
            pred[k] = same_chart ? sum - out_.uvs[uv_gc][k] : div_round(sum, 2);
          }
        const unsigned role = sym == kNew ? kRoleApexNew : kRoleApexOld;
        const std::uint32_t cw = corner_uv(w, h_uv[2], role, first_uv(w), pred,
                                           same_chart ? models_.uv_parallelogram : models_.uv_mean, nullptr);
        out_.uv_faces.push_back({a, b, cw});
      }
      front_.add_face(f, out_.faces.back());
    }
    if (out_.positions.size() != n_) fail("vertex count does not match the header");
    if (out_.uvs.size() != nuv_) fail("UV count does not match the header");
    if constexpr (!Encode)
      if (c_.rc.overrun()) fail("truncated chunk");
  }

  QuantizedKey out_;
  std::vector<std::uint32_t> order_;  // coded -> input (encoder)

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    if constexpr (Encode) throw Error("key frame coder: " + problem);  // a bug, not damage
    throw DecodeError(what_ + ": " + problem);
  }

  void prepare() {
    coded_.assign(src->positions.size(), kNone);
    uv_coded_.assign(src->uvs.size(), kNone);
    done_.assign(src->faces.size(), 0);
    edges_.reserve(3 * src->faces.size());
    for (std::uint32_t f = 0; f < src->faces.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const Tri& t = src->faces[f];
        edges_.emplace_back(
            edge_key(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]), f);
      }
    std::sort(edges_.begin(), edges_.end());
  }

  /// The first face not yet coded with the directed edge a -> b (input indices).
  std::uint32_t find_face(std::uint32_t a, std::uint32_t b) const {
    const std::uint64_t key = edge_key(a, b);
    auto it = std::lower_bound(edges_.begin(), edges_.end(), std::make_pair(key, std::uint32_t{0}));
    for (; it != edges_.end() && it->first == key; ++it)
      if (!done_[it->second]) return it->second;
    return kNone;
  }

  /// Predicts the UV of apex `w` of a face across the edge (u, v) from the
  /// shape of the triangle in space: the apex's foot on the edge and its
  /// height, mapped into the UV plane along the edge's UVs (tu, tv), on the
  /// side away from the face already decoded (UV tc). IEEE double, this order
  /// of operations (docs/FORMAT.md). False when the edge is degenerate.
  bool uv_from_geometry(std::uint32_t u, std::uint32_t v, std::uint32_t w, const IVec2& tu, const IVec2& tv,
                        const IVec2& tc, std::array<std::int64_t, 2>& pred) const {
    const IVec3& pu = out_.positions[u];
    const IVec3& pv = out_.positions[v];
    const IVec3& pw = out_.positions[w];
    double e[3], d[3];
    for (std::size_t i = 0; i < 3; ++i) {
      e[i] = static_cast<double>(pv[i]) - static_cast<double>(pu[i]);
      d[i] = static_cast<double>(pw[i]) - static_cast<double>(pu[i]);
    }
    const double le2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    const double tex = static_cast<double>(tv[0]) - static_cast<double>(tu[0]);
    const double tey = static_cast<double>(tv[1]) - static_cast<double>(tu[1]);
    if (le2 <= 0.0 || (tex == 0.0 && tey == 0.0)) return false;
    const double x = (d[0] * e[0] + d[1] * e[1] + d[2] * e[2]) / le2;
    double h2 = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
      const double r = d[i] - x * e[i];
      h2 += r * r;
    }
    const double scale = std::sqrt(h2 / le2);
    const double cx = static_cast<double>(tc[0]) - static_cast<double>(tu[0]);
    const double cy = static_cast<double>(tc[1]) - static_cast<double>(tu[1]);
    const double side = tex * cy - tey * cx;  // > 0: the decoded face lies left of the edge
    const double sgn = side > 0.0 ? -1.0 : 1.0;
    const double px = static_cast<double>(tu[0]) + x * tex + sgn * scale * -tey;
    const double py = static_cast<double>(tu[1]) + x * tey + sgn * scale * tex;
    if (!std::isfinite(px) || !std::isfinite(py) || std::fabs(px) > 1e15 || std::fabs(py) > 1e15)
      return false;
    pred[0] = static_cast<std::int64_t>(std::floor(px + 0.5));
    pred[1] = static_cast<std::int64_t>(std::floor(py + 0.5));
    return true;
  }

  std::uint32_t first_uv(std::uint32_t vertex) const { return vertex_uvs_.at(vertex, 0); }

  /// Codes the N coordinates of a new point: its residuals against `pred` (the
  /// encoder's point is `*value`), one model per coordinate.
  template <std::size_t N>
  std::array<std::int32_t, N> code_point(const std::array<std::int32_t, N>* value,
                                         const std::array<std::int64_t, N>& pred,
                                         std::array<IntModel, N>& models, const char* what) {
    std::array<std::int32_t, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      std::int64_t r = 0;
      if constexpr (Encode) r = std::int64_t{(*value)[i]} - pred[i];
      if (!c_.sint(models[i], r)) fail(std::string(what) + " residual out of range");
      const std::int64_t v = pred[i] + r;
      if (v < -kMaxCoordinate || v > kMaxCoordinate) fail(std::string(what) + " out of range");
      out[i] = static_cast<std::int32_t>(v);
    }
    return out;
  }

  /// Codes a new vertex (input index `orig` when encoding) predicted at `pred`.
  std::uint32_t new_vertex(std::uint32_t orig, const std::array<std::int64_t, 3>& pred,
                           std::array<IntModel, 3>& models) {
    if (out_.positions.size() >= n_) fail("more vertices than the header declares");
    const IVec3 p = code_point(Encode ? &q[orig] : nullptr, pred, models, "position");
    const auto id = static_cast<std::uint32_t>(out_.positions.size());
    out_.positions.push_back(p);
    last_pos_ = {p[0], p[1], p[2]};
    vertex_uvs_.add_vertex();
    front_.add_vertex();
    if constexpr (Encode) {
      coded_[orig] = id;
      order_.push_back(orig);
    }
    return id;
  }

  /// Codes the UV of one corner at `vertex`: `ref` (the UV across the gate, or
  /// the vertex's first), one the vertex already has, a new one, or any other.
  std::uint32_t corner_uv(std::uint32_t vertex, std::uint32_t orig_uv, unsigned role, std::uint32_t ref,
                          const std::array<std::int64_t, 2>& pred, std::array<IntModel, 2>& models,
                          unsigned* symbol_out) {
    unsigned sym = 0;
    std::uint32_t id = kNone, index = 0;
    if constexpr (Encode) {
      id = uv_coded_[orig_uv];
      if (id != kNone && id == ref) {
        sym = kUvRef;
      } else if (id == kNone) {
        sym = kUvNew;
      } else {
        index = vertex_uvs_.find(vertex, id);
        sym = index != kNone ? kUvList : kUvExplicit;
      }
    }
    c_.symbol(models_.uv_corner[role], sym);
    switch (sym) {
      case kUvRef:
        if (ref == kNone) fail("UV reference without a UV to refer to");
        id = ref;
        break;
      case kUvList:
        c_.uint(models_.uv_list, index);
        id = vertex_uvs_.at(vertex, index);
        if (id == kNone) fail("UV list index out of range");
        break;
      case kUvNew: {
        if (out_.uvs.size() >= nuv_) fail("more UVs than the header declares");
        const IVec2 t = code_point(Encode ? &qu[orig_uv] : nullptr, pred, models, "UV");
        id = static_cast<std::uint32_t>(out_.uvs.size());
        out_.uvs.push_back(t);
        last_uv_ = {t[0], t[1]};
        if constexpr (Encode) uv_coded_[orig_uv] = id;
        break;
      }
      default: {
        std::uint32_t back = 0;
        if constexpr (Encode) back = static_cast<std::uint32_t>(out_.uvs.size() - 1 - id);
        c_.uint(models_.uv_explicit, back);
        if (back >= out_.uvs.size()) fail("UV reference out of range");
        id = static_cast<std::uint32_t>(out_.uvs.size() - 1 - back);
      }
    }
    if (vertex_uvs_.find(vertex, id) == kNone) vertex_uvs_.push(vertex, id);
    if (symbol_out) *symbol_out = sym;
    return id;
  }

  /// A face that no open edge reaches: the first of a component (or one a
  /// non-manifold edge hid); its corners are new vertices or explicit ones.
  void seed(std::size_t& seed_ptr) {
    Tri t{};
    Tri tu{};
    if constexpr (Encode) {
      while (done_[seed_ptr]) ++seed_ptr;
      t = src->faces[seed_ptr];
      if (!src->uv_faces.empty()) tu = src->uv_faces[seed_ptr];
      done_[seed_ptr] = 1;
    }
    Tri face{};
    for (std::size_t k = 0; k < 3; ++k) {
      unsigned is_new = 0;
      if constexpr (Encode) is_new = coded_[t[k]] == kNone ? 1u : 0u;
      c_.bit(models_.seed_new, is_new);
      if (is_new) {
        face[k] = new_vertex(t[k], last_pos_, models_.pos_seed);
      } else {
        std::uint32_t back = 0;
        if constexpr (Encode) back = static_cast<std::uint32_t>(out_.positions.size() - 1 - coded_[t[k]]);
        c_.uint(models_.seed_vertex, back);
        if (back >= out_.positions.size()) fail("vertex reference out of range");
        face[k] = static_cast<std::uint32_t>(out_.positions.size() - 1 - back);
      }
    }
    if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2]) fail("face repeats a vertex");
    const auto f = static_cast<std::uint32_t>(out_.faces.size());
    out_.faces.push_back(face);
    if (nuv_ > 0) {
      Tri uvf{};
      for (std::size_t k = 0; k < 3; ++k)
        uvf[k] = corner_uv(face[k], tu[k], kRoleSeed, first_uv(face[k]), last_uv_, models_.uv_seed, nullptr);
      out_.uv_faces.push_back(uvf);
    }
    front_.add_face(f, face);
  }

  Coder<Encode>& c_;
  std::uint32_t n_, m_, nuv_;
  std::string what_;
  KeyModels models_;
  Front front_;
  UvLists vertex_uvs_;
  std::array<std::int64_t, 3> last_pos_{};
  std::array<std::int64_t, 2> last_uv_{};
  // Encoder only.
  std::vector<std::uint32_t> coded_, uv_coded_;
  std::vector<std::uint8_t> done_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges_;
};

}  // namespace

namespace {

/// round((p - origin) / step) per coordinate, clamped to the format's range.
template <typename V, std::size_t N>
std::array<std::int32_t, N> quantize_on(const V& p, const V& origin, double step) {
  std::array<std::int32_t, N> q{};
  const double lim = static_cast<double>(kMaxCoordinate);
  for (std::size_t a = 0; a < N; ++a) {
    const auto i = static_cast<Eigen::Index>(a);
    q[a] = static_cast<std::int32_t>(std::clamp(std::round((p[i] - origin[i]) / step), -lim, lim));
  }
  return q;
}

/// The key's coarse coordinates to grid units (times `quant`); false when one
/// leaves the format's range.
bool scale_by_quant(std::vector<IVec3>& positions, std::uint32_t quant) {
  for (IVec3& p : positions)
    for (std::int32_t& x : p) {
      const std::int64_t v = std::int64_t{x} * quant;
      if (v < -kMaxCoordinate || v > kMaxCoordinate) return false;
      x = static_cast<std::int32_t>(v);
    }
  return true;
}

}  // namespace

IVec3 Grid3::quantize(const Vec3& p) const { return quantize_on<Vec3, 3>(p, origin, step); }
Vec3 Grid3::point(const IVec3& q) const {
  return {origin.x() + step * q[0], origin.y() + step * q[1], origin.z() + step * q[2]};
}
IVec2 Grid2::quantize(const Vec2& p) const { return quantize_on<Vec2, 2>(p, origin, step); }
Vec2 Grid2::point(const IVec2& q) const { return {origin.x() + step * q[0], origin.y() + step * q[1]}; }

KeyBlock encode_key(const Mesh& mesh, const Grid3& grid, const KeyParameters& parameters) {
  const std::uint32_t quant = parameters.quant, lattice_shift = parameters.lattice_shift;
  const int uv_bits = parameters.uv_bits;
  if (parameters.residual_step < 1 || parameters.residual_step > kMaxQuant)
    throw Error("key frame coder: residual step out of range");
  if (quant < 1 || quant > kMaxQuant) throw Error("key frame coder: residual step out of range");
  if (lattice_shift > kMaxLatticeShift) throw Error("key frame coder: lattice shift out of range");
  Grid3 coarse = grid;
  coarse.step = grid.step * quant;
  if (mesh.empty()) throw MeshError("key frame coder: empty mesh");
  if (mesh.positions.size() >= kMaxVertices || mesh.faces.size() >= kMaxFaces)
    throw MeshError("key frame coder: mesh too large for the format");
  if (uv_bits < 1 || uv_bits > 20) throw Error("key frame coder: UV bits must be 1..20");
  const bool has_uv = mesh.has_uvs() && mesh.uv_faces.size() == mesh.faces.size();
  Grid2 uv_grid;
  if (has_uv) {
    Vec2 lo = mesh.uvs[0], hi = mesh.uvs[0];
    for (const Vec2& t : mesh.uvs) {
      lo = lo.cwiseMin(t);
      hi = hi.cwiseMax(t);
    }
    const double range = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    uv_grid.origin = lo;
    uv_grid.step = range > 0 ? range / static_cast<double>((1u << uv_bits) - 1u) : 1.0;
  }
  // Only UVs that some face uses are coded; the count is what the traversal meets.
  std::uint32_t used_uvs = 0;
  if (has_uv) {
    std::vector<std::uint8_t> used(mesh.uvs.size(), 0);
    for (const Tri& t : mesh.uv_faces)
      for (std::uint32_t i : t) used[i] = 1;
    for (std::uint8_t u : used) used_uvs += u;
  }
  std::uint32_t used_vertices = 0;
  {
    std::vector<std::uint8_t> used(mesh.positions.size(), 0);
    for (const Tri& t : mesh.faces)
      for (std::uint32_t i : t) used[i] = 1;
    for (std::uint8_t u : used) used_vertices += u;
  }
  const auto m = static_cast<std::uint32_t>(mesh.faces.size());

  Coder<true> coder;
  KeyCoder<true> kc(coder, used_vertices, m, used_uvs, "key frame");
  kc.src = &mesh;
  kc.q.reserve(mesh.positions.size());
  for (const Vec3& p : mesh.positions) kc.q.push_back(coarse.quantize(p));
  if (has_uv)
    for (const Vec2& t : mesh.uvs) kc.qu.push_back(uv_grid.quantize(t));
  kc.run();
  const std::vector<std::uint8_t> chunk = coder.rc.finish();

  ByteWriter w;
  w.u32(used_vertices);
  w.u32(m);
  w.u32(used_uvs);
  w.u32(quant);
  w.u32(parameters.residual_step);
  w.u32(lattice_shift);
  for (int a = 0; a < 3; ++a) w.f64(grid.origin[a]);
  w.f64(grid.step);
  w.f64(uv_grid.origin.x());
  w.f64(uv_grid.origin.y());
  w.f64(uv_grid.step);
  w.str(mesh.texture_path);
  w.str(mesh.material_name);
  w.bytes(chunk);

  KeyBlock out;
  out.bytes = w.take();
  out.order = std::move(kc.order_);
  out.decoded = std::move(kc.out_);
  if (!scale_by_quant(out.decoded.positions, quant))
    throw MeshError("key frame coder: positions beyond the format's range at this tolerance");
  out.decoded.quant = quant;
  out.decoded.residual_step = parameters.residual_step;
  out.decoded.lattice_shift = lattice_shift;
  out.decoded.grid = grid;
  out.decoded.uv_grid = uv_grid;
  out.decoded.texture = mesh.texture_path;
  out.decoded.material = mesh.material_name;
  return out;
}

namespace {

/// A name read from a stream goes into the files a decoder writes (an MTL's
/// `map_Kd`, an OBJ's `usemtl`): no control characters (a newline would add
/// lines), and a texture reference is relative, without "..".
void check_name(ByteReader& r, const std::string& name, const char* what, bool is_path) {
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      r.fail(std::string(what) + " holds a control character");
  if (!is_path || name.empty()) return;
  if (name[0] == '/' || name[0] == '\\' || (name.size() > 1 && name[1] == ':'))
    r.fail(std::string(what) + " '" + name + "' is absolute");
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find_first_of("/\\", start), name.size());
    if (name.compare(start, end - start, "..") == 0)
      r.fail(std::string(what) + " '" + name + "' leaves its folder");
    start = end + 1;
  }
}

}  // namespace

std::string key_texture_reference(const std::uint8_t* data, std::size_t size, const std::string& what) {
  ByteReader r(data, size, what);
  for (int i = 0; i < 6; ++i) (void)r.u32();  // counts, quant, residual step, lattice shift
  for (int i = 0; i < 7; ++i) (void)r.f64();  // the two grids
  std::string texture = r.str();
  check_name(r, texture, "texture reference", true);
  return texture;
}

QuantizedKey decode_key(const std::uint8_t* data, std::size_t size, const std::string& what) {
  ByteReader r(data, size, what);
  const std::uint32_t n = r.u32(), m = r.u32(), nuv = r.u32(), quant = r.u32();
  if (quant < 1 || quant > kMaxQuant) r.fail("residual step " + std::to_string(quant) + " out of range");
  const std::uint32_t residual_step = r.u32();
  if (residual_step < 1 || residual_step > kMaxQuant)
    r.fail("residual step " + std::to_string(residual_step) + " out of range");
  const std::uint32_t lattice_shift = r.u32();
  if (lattice_shift > kMaxLatticeShift)
    r.fail("lattice shift " + std::to_string(lattice_shift) + " out of range");
  Grid3 grid;
  for (int a = 0; a < 3; ++a) grid.origin[a] = r.f64();
  grid.step = r.f64();
  Grid2 uv_grid;
  uv_grid.origin.x() = r.f64();
  uv_grid.origin.y() = r.f64();
  uv_grid.step = r.f64();
  std::string texture = r.str(), material = r.str();
  check_name(r, texture, "texture reference", true);
  check_name(r, material, "material name", false);
  if (!grid.origin.allFinite() || !(grid.step > 0) || !std::isfinite(grid.step)) r.fail("bad position grid");
  if (!uv_grid.origin.allFinite() || !(uv_grid.step > 0) || !std::isfinite(uv_grid.step))
    r.fail("bad UV grid");
  const std::size_t chunk = r.left();
  // Every face costs at least one coded decision, every vertex and UV comes
  // from a face corner: bound the counts by the chunk's size before allocating.
  const std::uint64_t max_faces = kMaxDecisionsPerByte * chunk + 8;
  if (m == 0 || n < 3) r.fail("empty key frame");
  if (m > kMaxFaces || m > max_faces) r.fail("face count " + std::to_string(m) + " exceeds the limit");
  if (n > kMaxVertices || n > 3ull * m) r.fail("vertex count " + std::to_string(n) + " exceeds the limit");
  if (nuv > 3ull * m) r.fail("UV count " + std::to_string(nuv) + " exceeds the limit");
  Coder<false> coder(r.view(chunk), chunk);
  KeyCoder<false> kc(coder, n, m, nuv, what);
  kc.run();
  QuantizedKey key = std::move(kc.out_);
  if (!scale_by_quant(key.positions, quant)) r.fail("position out of range");
  key.quant = quant;
  key.residual_step = residual_step;
  key.lattice_shift = lattice_shift;
  key.grid = grid;
  key.uv_grid = uv_grid;
  key.texture = std::move(texture);
  key.material = std::move(material);
  return key;
}

Mesh to_mesh(const QuantizedKey& key, const std::vector<IVec3>& positions) {
  Mesh mesh;
  mesh.positions.reserve(positions.size());
  for (const IVec3& q : positions) mesh.positions.push_back(key.grid.point(q));
  mesh.faces = key.faces;
  if (!key.uv_faces.empty()) {
    mesh.uvs.reserve(key.uvs.size());
    for (const IVec2& t : key.uvs) mesh.uvs.push_back(key.uv_grid.point(t));
    mesh.uv_faces = key.uv_faces;
  }
  mesh.texture_path = key.texture;
  mesh.material_name = key.material;
  return mesh;
}

}  // namespace tempomesh::codec
