// The built-in sample capture: a deterministic, articulated synthetic figure
// polygonized anew every frame, with exact ground-truth correspondences.
#pragma once

#include "tempomesh/audio/sound.h"
#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

namespace tempomesh {

/// Options of the sample sequence. Units are millimetres, Y up, +Z forward.
struct SampleOptions {
  std::size_t frames = 60;            ///< Number of frames.
  std::size_t target_faces = 20000;   ///< Approximate faces per frame (sets the grid spacing).
  double fps = 30.0;                  ///< Frame rate; the walk cycle lasts 2 s.
  double motion = 1.0;                ///< Scale of every joint angle (0: a still figure).
  std::uint32_t texture_size = 1024;  ///< Side of the square texture atlas, pixels.
  /// Every frame its own UV layout (six planar charts per body part, none
  /// overlapping, in other atlas cells and mirrored in turn) and its own texture, painted from
  /// `sample_colour` on the rest surface times `sample_brightness` (a capture's light varies): an exact
  /// colour truth for texture transfer. Off: one atlas (`sample_texture`) for all frames.
  bool frame_textures = false;
  /// A sound track, `audio.wav` (48 kHz mono): a click at the start of every frame where a foot
  /// strikes (`sample_click_frames`) over a quiet hum, an exact truth for sync. Default on.
  bool sound = true;
};

/// The frames at whose start the sample's sound clicks: each foot strike (a leg at the front
/// of its swing: 0.5 s into the 2 s walk cycle and every 1 s after), the frame nearest it.
std::vector<std::size_t> sample_click_frames(const SampleOptions& options);
/// The sample's sound track (`SampleOptions::sound`): `options.frames` frames' time at 48 kHz,
/// mono; each click a 4 ms burst of a 2 kHz tone (Hann window, peak 0.8) starting exactly at its
/// frame's time, the hum a 110 Hz tone at 0.02.
Sound sample_sound(const SampleOptions& options);

/// The colour field of the per-frame textures at rest-space point `rest` (mm):
/// smooth waves of 130..500 mm in each channel, 25..230 (of 0..255).
Vec3 sample_colour(const Vec3& rest);
/// The brightness of frame `index` (multiplies `sample_colour`): 0.85 +- 0.15 over a 2 s cycle.
double sample_brightness(std::size_t index, double fps);

/// One generated frame.
struct SampleFrame {
  Mesh mesh;               ///< Posed surface (mm) with UVs; its own triangulation.
  std::vector<Vec3> rest;  ///< For each vertex of `mesh`, the rest-pose point it comes from (mm).
  double time = 0.0;       ///< Seconds since frame 0.
};

/// Below this many faces per frame the sample is polygonized at this many and remeshed down to
/// `SampleOptions::target_faces`, as a studio decimates a fine reconstruction (a polygonizer's
/// grid wider than a forearm would give every frame a shape of its own).
inline constexpr std::size_t kPolygonizedFaces = 20000;

/// A humanoid made of 20 capsules blended smoothly, on 11 bones, its arms hanging a little
/// away from its body. Frame i is the rest shape polygonized by marching tetrahedra on a grid
/// shifted by a different sub-cell offset every frame (so vertex count, order and triangulation
/// differ from frame to frame, as in a real capture), then posed at time i / fps by linear blend
/// skinning, the edges the skinning stretched halved (so the frame's triangles follow the posed
/// surface); with fewer faces than `kPolygonizedFaces`, then remeshed (remesh/remesh.h) to
/// `target_faces`.
///
/// Each vertex's rest-space point (`SampleFrame::rest`) is its ground truth:
/// two vertices of different frames with equal rest points correspond, and
/// any rest point maps to its posed position in every frame.
class SampleFigure {
 public:
  /// Calibrates the grid spacing for `options.target_faces` (set-up work).
  explicit SampleFigure(const SampleOptions& options = {});

  [[nodiscard]] SampleFrame frame(std::size_t index) const;
  /// Rest-pose surface, polygonized on the unshifted grid.
  [[nodiscard]] SampleFrame rest_frame() const;
  /// Where rest-space point `rest` is in frame `index` (mm): the ground-truth
  /// position of a tracked point in every frame.
  [[nodiscard]] Vec3 pose(const Vec3& rest, std::size_t index) const;
  /// Signed distance (approximately) from rest-space point `q` to the rest
  /// surface, negative inside, mm.
  [[nodiscard]] static double rest_distance(const Vec3& q);
  /// Grid spacing used by the polygonizer, mm (for `kPolygonizedFaces` faces when the target is
  /// fewer).
  [[nodiscard]] double grid_spacing() const { return spacing_; }
  [[nodiscard]] const SampleOptions& options() const { return options_; }

 private:
  SampleOptions options_;
  double spacing_ = 10.0;
  std::size_t remesh_vertices_ = 0;  // 0: the polygonized frames as they are
};

/// A frame's own texture (`SampleOptions::frame_textures`): each face's UV
/// triangle rasterized with `sample_colour` at the rest point of each texel
/// centre (barycentric in the face) times `brightness`, as a capture bakes a
/// frame's texture from its own mesh; a four-texel gutter; grey elsewhere.
Image paint_frame_texture(const SampleFrame& frame, std::uint32_t size, double brightness);

/// RGB texture atlas of the sample figure (`size` x `size`, row-major from the top).
std::vector<std::uint8_t> sample_texture(std::uint32_t size);

/// What `write_sample` wrote.
struct SampleWriteResult {
  std::size_t frames = 0;
  std::size_t min_faces = 0;
  std::size_t max_faces = 0;
  std::size_t min_vertices = 0;
  std::size_t max_vertices = 0;
  double grid_spacing = 0.0;
};

/// Writes the sample to `dir`: `frames/00000.obj` (+ `.mtl`) ... with
/// `frames/texture.png`, the ground truth `rest/00000.ply` (the same
/// triangles with rest-pose positions), `audio.wav` (with `options.sound`) and `sample.json`
/// describing it.
/// `progress(done)` is called after each frame when given. All or nothing:
/// the files are staged beside their destinations and moved into place when
/// every one is written (core/files.h's OutputSet).
/// The files `write_sample(dir, options)` writes.
std::vector<std::filesystem::path> sample_files(const std::filesystem::path& dir,
                                                const SampleOptions& options);

SampleWriteResult write_sample(const std::filesystem::path& dir, const SampleOptions& options = {},
                               const std::function<void(std::size_t)>& progress = {});

}  // namespace tempomesh
