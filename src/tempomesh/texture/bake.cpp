#include "tempomesh/texture/bake.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/walk.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>

namespace tempomesh {

struct KeyAtlas::State {
  int width = 0, height = 0;
  BakeOptions options;
  double max_distance = 0.0, cos_max_angle = 0.0;
  std::vector<Tri> faces;  // the key's faces (positions), for the deformed points
  // Covered texels, in row order: texel index, key face, barycentric weights.
  struct Texel {
    std::uint32_t index;
    std::uint32_t face;
    float b1, b2;  // b0 = 1 - b1 - b2
  };
  std::vector<Texel> texels;
  // The gutter ring by ring from the charts: texel gutter[k] takes the mean of the texels
  // gutter_from[gutter_first[k] .. gutter_first[k + 1]), its 8-neighbours in the charts or earlier rings.
  std::vector<std::uint32_t> gutter, gutter_first, gutter_from;
};

namespace {

/// Twice the signed area of (a, b, p) in texel space.
double edge(const Vec2& a, const Vec2& b, const Vec2& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

}  // namespace

KeyAtlas::KeyAtlas(const Mesh& key, int width, int height, const BakeOptions& options)
    : s_(std::make_unique<State>()) {
  if (!key.has_uvs() || key.uv_faces.size() != key.faces.size())
    throw MeshError("bake: the key frame has no UVs to bake into");
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw MeshError(
        fmt::format("bake: atlas size {} x {} out of range (1 to 16384 per side)", width, height));
  State& s = *s_;
  s.width = width;
  s.height = height;
  s.options = options;
  s.faces = key.faces;
  const BoundingBox box = bounding_box(key);
  s.max_distance = options.max_distance > 0 ? options.max_distance : 0.01 * box.diagonal();
  s.cos_max_angle = options.max_normal_angle >= 180.0  // no test (not a rounding-prone cos 180 = -1)
                        ? -2.0
                        : std::cos(std::max(options.max_normal_angle, 0.0) * std::numbers::pi / 180.0);

  // Rasterize every UV triangle: the texel centres inside it or on its edges;
  // where triangles share an edge or overlap, the first one keeps the texel.
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<std::uint32_t> owner(n, UINT32_MAX);
  std::vector<std::array<float, 2>> weights(n);
  for (std::size_t f = 0; f < key.faces.size(); ++f) {
    Vec2 t[3];
    for (int k = 0; k < 3; ++k) {
      const Vec2& uv = key.uvs[key.uv_faces[f][static_cast<std::size_t>(k)]];
      t[k] = Vec2(uv.x() * width, (1.0 - uv.y()) * height);  // texel space, y down
    }
    const double area = edge(t[0], t[1], t[2]);  // signed: a mirrored chart has it negative
    if (!(std::abs(area) > 1e-12)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].x(), t[1].x(), t[2].x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({t[0].x(), t[1].x(), t[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].y(), t[1].y(), t[2].y()}))));
    const int y1 =
        std::min(height - 1, static_cast<int>(std::ceil(std::max({t[0].y(), t[1].y(), t[2].y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const Vec2 p(x + 0.5, y + 0.5);
        const double b0 = edge(t[1], t[2], p) / area, b1 = edge(t[2], t[0], p) / area,
                     b2 = edge(t[0], t[1], p) / area;
        if (b0 < 0 || b1 < 0 || b2 < 0) continue;  // centres on an edge go to the first triangle
        const std::size_t i =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (owner[i] != UINT32_MAX) continue;
        owner[i] = static_cast<std::uint32_t>(f);
        weights[i] = {static_cast<float>(b1), static_cast<float>(b2)};
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (owner[i] != UINT32_MAX)
      s.texels.push_back({static_cast<std::uint32_t>(i), owner[i], weights[i][0], weights[i][1]});
  }
  // The gutter: options.gutter rings around the charts (8-neighbour steps), each texel the mean of its
  // neighbours filled before its ring (whatever order the charts' texels come in).
  constexpr std::uint8_t kEmpty = 255;
  std::vector<std::uint8_t> ring_of(n, kEmpty);  // 0: a chart texel, r: the gutter's r-th ring
  std::vector<std::uint32_t> ring;
  for (const State::Texel& t : s.texels) {
    ring_of[t.index] = 0;
    ring.push_back(t.index);
  }
  auto neighbours = [&](std::uint32_t i, auto&& fn) {
    const int x = static_cast<int>(i % static_cast<std::uint32_t>(width)),
              y = static_cast<int>(i / static_cast<std::uint32_t>(width));
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if ((dx || dy) && nx >= 0 && ny >= 0 && nx < width && ny < height)
          fn(static_cast<std::uint32_t>(ny * width + nx));
      }
    }
  };
  s.gutter_first.push_back(0);
  const int rings = std::clamp(options.gutter, 0, 254);
  for (int r = 1; r <= rings && !ring.empty(); ++r) {
    std::vector<std::uint32_t> next;
    for (const std::uint32_t i : ring) {
      neighbours(i, [&](std::uint32_t j) {
        if (ring_of[j] != kEmpty) return;
        ring_of[j] = static_cast<std::uint8_t>(r);
        next.push_back(j);
      });
    }
    std::sort(next.begin(), next.end());
    for (const std::uint32_t j : next) {
      neighbours(j, [&](std::uint32_t k) {
        if (ring_of[k] < r) s.gutter_from.push_back(k);
      });
      s.gutter.push_back(j);
      s.gutter_first.push_back(static_cast<std::uint32_t>(s.gutter_from.size()));
    }
    ring = std::move(next);
  }
}

KeyAtlas::~KeyAtlas() = default;
KeyAtlas::KeyAtlas(KeyAtlas&&) noexcept = default;
KeyAtlas& KeyAtlas::operator=(KeyAtlas&&) noexcept = default;

int KeyAtlas::width() const { return s_->width; }
int KeyAtlas::height() const { return s_->height; }
std::size_t KeyAtlas::covered_texels() const { return s_->texels.size(); }

void KeyAtlas::fill_gutter(Image& image) const {
  if (image.width != s_->width || image.height != s_->height)
    throw MeshError(fmt::format("bake: image of {} x {} for an atlas of {} x {}", image.width, image.height,
                                s_->width, s_->height));
  const State& s = *s_;
  for (std::size_t k = 0; k < s.gutter.size(); ++k) {
    const std::uint32_t b = s.gutter_first[k], e = s.gutter_first[k + 1];
    unsigned sum[3] = {0, 0, 0};
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint8_t* from = image.rgb.data() + 3 * static_cast<std::size_t>(s.gutter_from[i]);
      for (int c = 0; c < 3; ++c) sum[c] += from[c];
    }
    std::uint8_t* to = image.rgb.data() + 3 * static_cast<std::size_t>(s.gutter[k]);
    const unsigned count = e - b;  // at least 1: a ring's texel has a neighbour in the ring before
    for (int c = 0; c < 3; ++c) to[c] = static_cast<std::uint8_t>((sum[c] + count / 2) / count);
  }
}

Image KeyAtlas::bake(const std::vector<Vec3>& positions, const Mesh& frame, const TriangleBvh& frame_bvh,
                     const Image& texture, const Image* previous, BakeReport* report) const {
  const auto start = std::chrono::steady_clock::now();
  const State& s = *s_;
  if (!frame.has_uvs() || frame.uv_faces.size() != frame.faces.size())
    throw MeshError("bake: the frame has no UVs to read its texture with");
  if (texture.empty()) throw MeshError("bake: the frame's texture is empty");
  for (const Tri& f : s.faces) {
    if (std::max({f[0], f[1], f[2]}) >= positions.size())
      throw MeshError(fmt::format("bake: {} positions for a key of more vertices", positions.size()));
  }
  if (previous && (previous->width != s.width || previous->height != s.height))
    throw MeshError(fmt::format("bake: previous image of {} x {} for an atlas of {} x {}", previous->width,
                                previous->height, s.width, s.height));
  Image out(s.width, s.height);
  if (previous) out.rgb = previous->rgb;
  const std::vector<Vec3> frame_normal = face_normals(frame);  // unit (zero where degenerate)
  const FaceWalker walker(frame);

  // Whether the frame point `c` passes the checks against the key face's normal n0; its UV then.
  auto accept = [&](const ClosestPoint& c, const Vec3& n0, Vec2& uv) {
    const Vec3& n1 = frame_normal[c.face];
    // n0 and n1 unit, or zero where degenerate (which passes: no direction to compare)
    if (c.distance > s.max_distance ||
        (s.cos_max_angle > -2.0 && !(n0.dot(n1) >= s.cos_max_angle * n0.squaredNorm() * n1.squaredNorm())))
      return false;
    const Tri& u = frame.uv_faces[c.face];
    uv = c.barycentric[0] * frame.uvs[u[0]] + c.barycentric[1] * frame.uvs[u[1]] +
         c.barycentric[2] * frame.uvs[u[2]];
    return true;
  };
  // Per key face: its unit normal in the frame, and the frame face nearest to its centre (from the
  // tree, with the last face's as a first guess), where the walks of its texels start. (Walks from
  // the key's vertices' nearest faces to the centres instead: 0.3 dB lower on Liam, for 10 % less time.)
  std::vector<Vec3> key_normal(s.faces.size());
  std::vector<std::uint32_t> face_start(s.faces.size());
  parallel_for(s.faces.size(), [&](std::size_t b, std::size_t e) {
    std::uint32_t last = UINT32_MAX;
    for (std::size_t f = b; f < e; ++f) {
      const Tri& t = s.faces[f];
      const Vec3 n = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
      const double length = n.norm();
      key_normal[f] = length > 0 ? Vec3(n / length) : Vec3::Zero();
      last = face_start[f] =
          frame_bvh.closest((positions[t[0]] + positions[t[1]] + positions[t[2]]) / 3.0, last).face;
    }
  });
  // Per texel: its point on the deformed key; its nearest frame point by a walk from its key face's
  // start (not from where the last texel's walk ended: walks that start where others ended drift into
  // the small dents of a captured surface, 0.2 dB on Liam); a point the walk cannot place, or whose
  // place fails the checks, is looked up in the tree (the exact answer; only that one can refuse it).
  std::vector<std::uint8_t> kept(s.texels.size(), 0);
  std::atomic<std::size_t> searched_total{0};
  parallel_for(
      s.texels.size(),
      [&](std::size_t b, std::size_t e) {
        std::size_t searched = 0;
        for (std::size_t i = b; i < e; ++i) {
          const State::Texel& t = s.texels[i];
          const Tri& f = s.faces[t.face];
          const double b1 = t.b1, b2 = t.b2, b0 = 1.0 - b1 - b2;
          const std::uint32_t from = face_start[t.face];
          const Vec3& normal = key_normal[t.face];
          const Vec3 p = b0 * positions[f[0]] + b1 * positions[f[1]] + b2 * positions[f[2]];
          ClosestPoint c;
          Vec2 uv;
          if (s.options.exact || !walker.walk(p, from, c) || !accept(c, normal, uv)) {
            ++searched;
            c = frame_bvh.closest(p, from);
            if (!accept(c, normal, uv)) {
              kept[i] = 1;
              continue;
            }
          }
          const Rgb rgb = sample_bilinear_rgb(texture, uv);
          std::copy(rgb.begin(), rgb.end(), out.rgb.begin() + 3 * static_cast<std::ptrdiff_t>(t.index));
        }
        searched_total += searched;
      },
      4096);
  fill_gutter(out);
  if (report) {
    report->covered = s.texels.size();
    report->kept = static_cast<std::size_t>(std::count(kept.begin(), kept.end(), 1));
    report->transferred = report->covered - report->kept;
    report->gutter = s.gutter.size();
    report->searched = searched_total.load();
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return out;
}

const Image& GroupBaker::key(const Mesh& key, Image texture) {
  if (texture.empty()) throw MeshError("bake: the key frame's texture is empty");
  const int w = options_.width > 0 ? options_.width : texture.width;
  const int h = options_.height > 0 ? options_.height : texture.height;
  atlas_ = std::make_unique<KeyAtlas>(key, w, h, options_);
  if (texture.width == w && texture.height == h) {
    last_ = std::move(texture);
  } else {  // another atlas size: the key's own texture resampled (its UVs index it as they are)
    last_ = resample_bilinear(texture, w, h);
  }
  // The gutter as every baked frame has it: the group's pictures then differ
  // only where the colours do (a video codec codes the difference).
  atlas_->fill_gutter(last_);
  return last_;
}

const Image& GroupBaker::frame(const std::vector<Vec3>& positions, const Mesh& frame, const Image& texture,
                               BakeReport* report, const TriangleBvh* frame_bvh) {
  if (!atlas_) throw MeshError("bake: a tracked frame before any key frame");
  const auto start = std::chrono::steady_clock::now();
  std::optional<TriangleBvh> own;
  if (!frame_bvh) frame_bvh = &own.emplace(frame, /*signs=*/false);
  if (frame_bvh->face_count() != frame.faces.size())
    throw MeshError(fmt::format("bake: a tree of {} faces for a frame of {}", frame_bvh->face_count(),
                                frame.faces.size()));
  last_ = atlas_->bake(positions, frame, *frame_bvh, texture, &last_, report);
  // The report's time includes the tree when this call built it.
  if (report)
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return last_;
}

}  // namespace tempomesh
