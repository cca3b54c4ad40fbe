#include "tempomesh/eval/colour.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/spatial/bvh.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tempomesh {

Vec3 srgb_to_lab(const Vec3& rgb) {
  auto linear = [](double c) {
    c /= 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  const double r = linear(rgb[0]), g = linear(rgb[1]), b = linear(rgb[2]);
  // sRGB to XYZ (D65), relative to the white point.
  const double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / 0.95047;
  const double y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / 1.08883;
  auto f = [](double t) { return t > 216.0 / 24389.0 ? std::cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0; };
  const double fx = f(x), fy = f(y), fz = f(z);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

double ciede2000(const Vec3& lab1, const Vec3& lab2) {
  constexpr double kPi = std::numbers::pi;
  auto deg = [](double rad) { return rad * 180.0 / kPi; };
  auto rad = [](double d) { return d * kPi / 180.0; };
  const double l1 = lab1[0], a1 = lab1[1], b1 = lab1[2], l2 = lab2[0], a2 = lab2[1], b2 = lab2[2];
  const double c1 = std::hypot(a1, b1), c2 = std::hypot(a2, b2);
  const double cbar7 = std::pow(0.5 * (c1 + c2), 7.0);
  const double g = 0.5 * (1.0 - std::sqrt(cbar7 / (cbar7 + std::pow(25.0, 7.0))));
  const double a1p = (1.0 + g) * a1, a2p = (1.0 + g) * a2;
  const double c1p = std::hypot(a1p, b1), c2p = std::hypot(a2p, b2);
  auto hue = [&](double b, double ap) {
    if (b == 0.0 && ap == 0.0) return 0.0;
    const double h = deg(std::atan2(b, ap));
    return h < 0 ? h + 360.0 : h;
  };
  const double h1p = hue(b1, a1p), h2p = hue(b2, a2p);
  const double dlp = l2 - l1, dcp = c2p - c1p;
  double dhp = 0.0;
  if (c1p * c2p != 0.0) {
    dhp = h2p - h1p;
    if (dhp > 180.0) dhp -= 360.0;
    if (dhp < -180.0) dhp += 360.0;
  }
  const double dHp = 2.0 * std::sqrt(c1p * c2p) * std::sin(rad(dhp / 2.0));
  const double lbar = 0.5 * (l1 + l2), cbarp = 0.5 * (c1p + c2p);
  double hbarp = h1p + h2p;
  if (c1p * c2p != 0.0) {
    if (std::abs(h1p - h2p) <= 180.0)
      hbarp *= 0.5;
    else
      hbarp = h1p + h2p < 360.0 ? 0.5 * (h1p + h2p + 360.0) : 0.5 * (h1p + h2p - 360.0);
  }
  const double t = 1.0 - 0.17 * std::cos(rad(hbarp - 30.0)) + 0.24 * std::cos(rad(2.0 * hbarp)) +
                   0.32 * std::cos(rad(3.0 * hbarp + 6.0)) - 0.20 * std::cos(rad(4.0 * hbarp - 63.0));
  const double dtheta = 30.0 * std::exp(-std::pow((hbarp - 275.0) / 25.0, 2.0));
  const double cbarp7 = std::pow(cbarp, 7.0);
  const double rc = 2.0 * std::sqrt(cbarp7 / (cbarp7 + std::pow(25.0, 7.0)));
  const double sl =
      1.0 + 0.015 * (lbar - 50.0) * (lbar - 50.0) / std::sqrt(20.0 + (lbar - 50.0) * (lbar - 50.0));
  const double sc = 1.0 + 0.045 * cbarp, sh = 1.0 + 0.015 * cbarp * t;
  const double rt = -std::sin(rad(2.0 * dtheta)) * rc;
  const double x = dlp / sl, y = dcp / sc, z = dHp / sh;
  return std::sqrt(x * x + y * y + z * z + rt * y * z);
}

namespace {

void need_uvs(const Mesh& m, const char* which) {
  if (m.faces.empty() || m.uv_faces.size() != m.faces.size() || m.uvs.empty())
    throw MeshError(std::string("colour: the ") + which + " mesh has no UVs");
}

/// Barycentric coordinates of `p` (on or near the triangle) in face f.
Vec3 barycentric(const Mesh& m, std::uint32_t f, const Vec3& p) {
  const Tri& face = m.faces[f];
  const Vec3 a = m.positions[face[0]], e0 = m.positions[face[1]] - a, e1 = m.positions[face[2]] - a,
             d = p - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = d.dot(e0), d21 = d.dot(e1);
  const double den = d00 * d11 - d01 * d01;
  if (!(std::abs(den) > 0)) return {1.0, 0.0, 0.0};
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1.0 - v - w, v, w};
}

Vec3 colour_at(const Mesh& m, const Image& texture, std::uint32_t f, const Vec3& bary) {
  const Tri& t = m.uv_faces[f];
  const Vec2 uv = bary[0] * m.uvs[t[0]] + bary[1] * m.uvs[t[1]] + bary[2] * m.uvs[t[2]];
  return sample_bilinear(texture, uv);
}

ColourDirection one_way(const Mesh& source, const Image& source_texture, const Mesh& target,
                        const Image& target_texture, const ColourOptions& options) {
  const SurfaceSamples samples = sample_surface(source, options.sampling);
  const TriangleBvh bvh(target, /*signs=*/false);
  const std::size_t n = samples.points.size();
  const std::size_t chunks = std::max<std::size_t>(1, std::min<std::size_t>(64, n / 2048));
  std::vector<Vec3> se(chunks, Vec3::Zero());
  std::vector<double> de(chunks, 0.0);
  detail::run_chunks(chunks, [&](std::size_t c) {
    const std::size_t b = n * c / chunks, e = n * (c + 1) / chunks;
    std::uint32_t hint = UINT32_MAX;
    for (std::size_t i = b; i < e; ++i) {
      const Vec3& p = samples.points[i];
      const Vec3 a =
          colour_at(source, source_texture, samples.faces[i], barycentric(source, samples.faces[i], p));
      const ClosestPoint q = bvh.closest(p, hint);
      hint = q.face;
      const Vec3 t = colour_at(target, target_texture, q.face, q.barycentric);
      const Vec3 d = bt709_ycbcr(a) - bt709_ycbcr(t);
      se[c] += d.cwiseProduct(d);
      de[c] += ciede2000(srgb_to_lab(a), srgb_to_lab(t));
    }
  });
  ColourDirection out;
  out.samples = n;
  if (n == 0) return out;
  Vec3 sum = Vec3::Zero();
  double de_sum = 0.0;
  for (std::size_t c = 0; c < chunks; ++c) {
    sum += se[c];
    de_sum += de[c];
  }
  out.mse = sum / static_cast<double>(n);
  for (int k = 0; k < 3; ++k)
    out.psnr[k] = out.mse[k] > 0 ? 10.0 * std::log10(255.0 * 255.0 / out.mse[k]) : 99.0;
  out.delta_e = de_sum / static_cast<double>(n);
  return out;
}

}  // namespace

std::vector<double> vertex_colour_error(const Mesh& reference, const Image& reference_texture,
                                        const Mesh& test, const Image& test_texture) {
  need_uvs(reference, "reference");
  need_uvs(test, "test");
  if (reference_texture.empty() || test_texture.empty()) throw MeshError("colour: a texture is empty");
  // Per corner: a point a quarter of the way from the vertex to its face's centre (inside the face's
  // chart, not on the seam a vertex often lies on), its colour against the reference's nearest point;
  // per vertex the mean over its corners.
  const TriangleBvh bvh(reference, /*signs=*/false);
  const std::size_t nf = test.faces.size();
  std::vector<double> corner(3 * nf, 0.0);
  parallel_for(nf, [&](std::size_t b, std::size_t e) {
    std::uint32_t hint = UINT32_MAX;
    for (std::size_t f = b; f < e; ++f)
      for (int k = 0; k < 3; ++k) {
        Vec3 bary = Vec3::Constant(0.25 / 3.0);
        bary[k] += 0.75;
        const Tri& t = test.faces[f];
        const Vec3 p =
            bary[0] * test.positions[t[0]] + bary[1] * test.positions[t[1]] + bary[2] * test.positions[t[2]];
        const ClosestPoint q = bvh.closest(p, hint);
        hint = q.face;
        const Vec3 a = colour_at(test, test_texture, static_cast<std::uint32_t>(f), bary);
        const Vec3 r = colour_at(reference, reference_texture, q.face, q.barycentric);
        corner[3 * f + static_cast<std::size_t>(k)] = ciede2000(srgb_to_lab(a), srgb_to_lab(r));
      }
  });
  std::vector<double> sum(test.positions.size(), 0.0);
  std::vector<int> count(test.positions.size(), 0);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = test.faces[f][static_cast<std::size_t>(k)];
      sum[v] += corner[3 * f + static_cast<std::size_t>(k)];
      ++count[v];
    }
  for (std::size_t v = 0; v < sum.size(); ++v) sum[v] = count[v] ? sum[v] / count[v] : 0.0;
  return sum;
}

ColourComparison compare_colour(const Mesh& reference, const Image& reference_texture, const Mesh& test,
                                const Image& test_texture, const ColourOptions& options) {
  need_uvs(reference, "reference");
  need_uvs(test, "test");
  if (reference_texture.empty() || test_texture.empty()) throw MeshError("colour: a texture is empty");
  ColourComparison out;
  out.ref_to_test = one_way(reference, reference_texture, test, test_texture, options);
  out.test_to_ref = one_way(test, test_texture, reference, reference_texture, options);
  return out;
}

}  // namespace tempomesh
