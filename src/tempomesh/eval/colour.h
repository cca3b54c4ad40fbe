// Colour error between two textured meshes, as MPEG's mesh metric measures
// textured meshes: points sampled on one surface with their texture colour,
// against the colour of the nearest point on the other surface, both ways;
// PSNR of each BT.709 channel (Y, Cb, Cr; 8-bit peak) and the mean CIEDE2000
// colour difference.
#pragma once

#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/sampling.h"

namespace tempomesh {

/// Options for `compare_colour`.
struct ColourOptions {
  SamplingOptions sampling;  ///< Points on each surface (the same options both ways). Default 200 000.
};

/// One direction: points on the source surface against the other surface.
struct ColourDirection {
  std::size_t samples = 0;
  Vec3 mse = Vec3::Zero();   ///< Per channel Y, Cb, Cr (0..255 scale).
  Vec3 psnr = Vec3::Zero();  ///< 10 log10(255^2 / mse), dB; 99 for a channel with mse 0.
  double delta_e = 0.0;      ///< Mean CIEDE2000 difference (sRGB, D65).
};

/// What `compare_colour` measured.
struct ColourComparison {
  ColourDirection ref_to_test;  ///< Points on the reference, colours looked up on the test.
  ColourDirection test_to_ref;
  /// The worse direction's PSNR per channel (as D1 takes the worse MSE).
  [[nodiscard]] Vec3 psnr() const { return ref_to_test.psnr.cwiseMin(test_to_ref.psnr); }
  /// The larger mean Delta E of the two directions.
  [[nodiscard]] double delta_e() const { return std::max(ref_to_test.delta_e, test_to_ref.delta_e); }
};

/// Colour of `test` (its UVs into `test_texture`) against `reference` (into
/// `reference_texture`). Both meshes need UVs (`uv_faces`); throws MeshError otherwise.
ColourComparison compare_colour(const Mesh& reference, const Image& reference_texture, const Mesh& test,
                                const Image& test_texture, const ColourOptions& options = {});

/// Per vertex of `test`: the mean over its faces of the CIEDE2000 difference
/// between the colour a quarter of the way from the vertex to the face's
/// centre (inside the face's chart: a vertex often lies on a seam) and the
/// colour of the nearest point of `reference` (for an error map coloured by
/// colour, `eval --error-map-by colour`). Throws MeshError
/// without UVs or with an empty texture.
std::vector<double> vertex_colour_error(const Mesh& reference, const Image& reference_texture,
                                        const Mesh& test, const Image& test_texture);

/// CIE L*a*b* (D65) of an sRGB colour (0..255 per channel).
Vec3 srgb_to_lab(const Vec3& rgb);
/// The CIEDE2000 difference of two L*a*b* colours (Sharma, Wu and Dalal 2005).
double ciede2000(const Vec3& lab1, const Vec3& lab2);

}  // namespace tempomesh
