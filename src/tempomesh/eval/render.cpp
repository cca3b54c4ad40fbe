#include "tempomesh/eval/render.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace tempomesh {

RenderView parse_render_view(const std::string& name) {
  if (name == "front") return RenderView::front;
  if (name == "back") return RenderView::back;
  if (name == "left") return RenderView::left;
  if (name == "right") return RenderView::right;
  throw Error("view " + name + ": expected front, back, left or right");
}

namespace {

/// Screen x (right), y (up) and depth (towards the camera) of a point.
Vec3 project(const Vec3& p, RenderView view) {
  switch (view) {
    case RenderView::front:
      return {p.x(), p.y(), p.z()};
    case RenderView::back:
      return {-p.x(), p.y(), -p.z()};
    case RenderView::left:
      return {p.z(), p.y(), -p.x()};  // from -X
    case RenderView::right:
      return {-p.z(), p.y(), p.x()};  // from +X
  }
  return p;
}

}  // namespace

Image render_textured(const Mesh& mesh, const Image& texture, const RenderOptions& options) {
  if (options.height < 8 || options.height > 8192) throw Error("render: the height must be 8..8192 pixels");
  if (mesh.faces.empty()) throw MeshError("render: the mesh has no faces");
  Vec3 lo = options.box_min, hi = options.box_max;
  if (!(lo.x() <= hi.x())) {
    const BoundingBox b = bounding_box(mesh);
    lo = b.min;
    hi = b.max;
  }
  // The box's screen extent (its eight corners projected), with a 4 % margin.
  Vec3 slo = Vec3::Constant(std::numeric_limits<double>::infinity()), shi = -slo;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    const Vec3 s = project(corner, options.view);
    slo = slo.cwiseMin(s);
    shi = shi.cwiseMax(s);
  }
  const double span_y = std::max(shi.y() - slo.y(), 1e-12), margin = 0.04 * span_y;
  const double scale = (options.height - 1) / (span_y + 2 * margin);
  const int width =
      std::clamp(static_cast<int>(std::ceil((shi.x() - slo.x() + 2 * margin) * scale)) + 1, 8, 8192);
  Image out(width, options.height);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.set(x, y, options.background);
  std::vector<double> depth(static_cast<std::size_t>(width) * static_cast<std::size_t>(options.height),
                            -std::numeric_limits<double>::infinity());
  const bool textured = mesh.has_uvs() && !texture.empty();
  const std::vector<Vec3> normals = face_normals(mesh);
  std::vector<Vec3> screen(mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3 s = project(mesh.positions[v], options.view);
    screen[v] = {(s.x() - slo.x() + margin) * scale, (shi.y() + margin - s.y()) * scale, s.z()};
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    const Vec3 &a = screen[t[0]], &b = screen[t[1]], &c = screen[t[2]];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()})))),
              x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()})))),
              y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()})))),
              y1 = std::min(options.height - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    const Vec3 n = project(normals[f], options.view);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        const std::size_t i =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
        if (z <= depth[i]) continue;
        depth[i] = z;
        Vec3 colour;
        if (textured) {
          const Tri& u = mesh.uv_faces[f];
          colour = sample_bilinear(texture, w0 * mesh.uvs[u[0]] + w1 * mesh.uvs[u[1]] + w2 * mesh.uvs[u[2]]);
        } else {
          colour = Vec3::Constant(60.0 + 180.0 * std::abs(n.z()));
        }
        out.set(x, y, to_rgb(colour));
      }
  }
  return out;
}

Image side_by_side(const Image& left, const Image& right, int gap, const Rgb& background) {
  const int h = std::max(left.height, right.height);
  Image out(left.width + gap + right.width, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < out.width; ++x) out.set(x, y, background);
  for (int y = 0; y < left.height; ++y)
    for (int x = 0; x < left.width; ++x) out.set(x, y, left.at(x, y));
  for (int y = 0; y < right.height; ++y)
    for (int x = 0; x < right.width; ++x) out.set(left.width + gap + x, y, right.at(x, y));
  return out;
}

}  // namespace tempomesh
