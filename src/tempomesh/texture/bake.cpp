#include "tempomesh/texture/bake.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/spatial/bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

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
  // The gutter in fill order: each texel copies one already filled (breadth first from the charts).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> gutter;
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
  // The gutter: breadth first from the chart texels, options.gutter rings.
  std::vector<std::uint8_t> filled(n, 0);
  std::vector<std::uint32_t> ring;
  for (const State::Texel& t : s.texels) {
    filled[t.index] = 1;
    ring.push_back(t.index);
  }
  for (int r = 0; r < options.gutter && !ring.empty(); ++r) {
    std::vector<std::uint32_t> next;
    for (const std::uint32_t i : ring) {
      const int x = static_cast<int>(i % static_cast<std::uint32_t>(width)),
                y = static_cast<int>(i / static_cast<std::uint32_t>(width));
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          const auto j = static_cast<std::uint32_t>(ny * width + nx);
          if (filled[j]) continue;
          filled[j] = 1;
          s.gutter.emplace_back(j, i);
          next.push_back(j);
        }
      }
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
  for (const auto& [to, from] : s_->gutter) {
    std::copy_n(image.rgb.begin() + 3 * static_cast<std::ptrdiff_t>(from), 3,
                image.rgb.begin() + 3 * static_cast<std::ptrdiff_t>(to));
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
  const std::vector<std::uint32_t> face_chart = face_uv_charts(frame);

  // One look-up: the nearest frame point to p, whether it passes the checks against the key face's
  // normal n0, and its UV in the frame's atlas.
  auto look_up = [&](const Vec3& p, const Vec3& n0, std::uint32_t hint, ClosestPoint& c, Vec2& uv) {
    c = frame_bvh.closest(p, hint);
    const Vec3& n1 = frame_normal[c.face];
    if (c.distance > s.max_distance ||
        (s.cos_max_angle > -2.0 && !(n0.dot(n1) >= s.cos_max_angle * n0.norm() * n1.norm())))
      return false;
    const Tri& u = frame.uv_faces[c.face];
    uv = c.barycentric[0] * frame.uvs[u[0]] + c.barycentric[1] * frame.uvs[u[1]] +
         c.barycentric[2] * frame.uvs[u[2]];
    return true;
  };
  // Per key face: three samples 4/5 of the way from its centre to its corners. Where all three pass and
  // land in one chart of the frame, and the centre looked up lands within `map_tolerance` of where their
  // map puts it, the frame's UV is taken as affine across the face (the map through the samples,
  // extended to the corners); elsewhere (a face across the frame's seams, a part the frame
  // does not show) every texel is looked up on its own.
  constexpr double kSpread = 0.8;
  struct FaceMap {
    Vec2 corner_uv[3];
    Vec3 normal;
    std::uint32_t hint = UINT32_MAX;
    bool affine = false;
  };
  std::vector<FaceMap> maps(s.faces.size());
  parallel_for(s.faces.size(), [&](std::size_t b, std::size_t e) {
    std::uint32_t last = UINT32_MAX;
    for (std::size_t f = b; f < e; ++f) {
      const Tri& t = s.faces[f];
      FaceMap& m = maps[f];
      m.normal = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
      const Vec3 centre = (positions[t[0]] + positions[t[1]] + positions[t[2]]) / 3.0;
      Vec2 uv[3];
      bool ok = !s.options.exact;
      std::uint32_t first_chart = 0;
      for (int k = 0; k < 3 && (ok || k == 0); ++k) {
        ClosestPoint c;
        const bool pass = look_up(centre + kSpread * (positions[t[static_cast<std::size_t>(k)]] - centre),
                                  m.normal, last, c, uv[k]);
        last = c.face;
        if (k == 0) {
          m.hint = c.face;
          first_chart = face_chart[c.face];
        }
        ok = ok && pass && face_chart[c.face] == first_chart;
      }
      if (!ok) continue;
      const Vec2 mid = (uv[0] + uv[1] + uv[2]) / 3.0;
      // The check of the map: the centre looked up lands where the map puts it.
      ClosestPoint c;
      Vec2 at_centre;
      if (!look_up(centre, m.normal, last, c, at_centre) || face_chart[c.face] != first_chart ||
          std::abs(at_centre.x() - mid.x()) * s.width > s.options.map_tolerance ||
          std::abs(at_centre.y() - mid.y()) * s.height > s.options.map_tolerance)
        continue;
      for (int k = 0; k < 3; ++k) m.corner_uv[k] = mid + (uv[k] - mid) / kSpread;
      m.affine = true;
    }
  });
  std::vector<std::uint8_t> kept(s.texels.size(), 0);
  parallel_for(
      s.texels.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const State::Texel& t = s.texels[i];
          const FaceMap& m = maps[t.face];
          const double b1 = t.b1, b2 = t.b2, b0 = 1.0 - b1 - b2;
          Vec2 uv;
          if (m.affine) {
            uv = b0 * m.corner_uv[0] + b1 * m.corner_uv[1] + b2 * m.corner_uv[2];
          } else {
            const Tri& f = s.faces[t.face];
            ClosestPoint c;
            if (!look_up(b0 * positions[f[0]] + b1 * positions[f[1]] + b2 * positions[f[2]], m.normal, m.hint,
                         c, uv)) {
              kept[i] = 1;
              continue;
            }
          }
          const Rgb rgb = to_rgb(sample_bilinear(texture, uv));
          std::copy(rgb.begin(), rgb.end(), out.rgb.begin() + 3 * static_cast<std::ptrdiff_t>(t.index));
        }
      },
      4096);
  if (report) {
    report->affine_faces = static_cast<std::size_t>(
        std::count_if(maps.begin(), maps.end(), [](const FaceMap& m) { return m.affine; }));
  }
  fill_gutter(out);
  if (report) {
    report->covered = s.texels.size();
    report->kept = static_cast<std::size_t>(std::count(kept.begin(), kept.end(), 1));
    report->transferred = report->covered - report->kept;
    report->gutter = s.gutter.size();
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
                               BakeReport* report) {
  if (!atlas_) throw MeshError("bake: a tracked frame before any key frame");
  const TriangleBvh bvh(frame, /*signs=*/false);
  last_ = atlas_->bake(positions, frame, bvh, texture, &last_, report);
  return last_;
}

}  // namespace tempomesh
