// Tracked frames as files (`tempomesh track`): the run (pipeline/driver.h) into one sink that
// writes every tracked frame as a mesh with its group's connectivity and UVs, numbered by the
// input frame it tracks, and, with a texture track, each frame's own texture re-baked onto
// its key frame's atlas (the same baking the stream's texture track does, at the tracked
// positions instead of the decoded ones).
#pragma once

#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/texture/bake.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `track_sequence`.
struct TrackFilesOptions {
  /// The run's; with `run.texture.enabled` every frame's texture is re-baked into `texture_folder`.
  PipelineOptions run;
  FrameFormat format = FrameFormat::obj;
  std::filesystem::path folder;  ///< The tracked frames: `NNNNN.obj` (or .ply), N the input frame.
  std::filesystem::path
      texture_folder;  ///< With a texture track: `NNNNN.png`, named by the frames' materials.
};

/// What tracking did with one frame: `TrackedFrame`'s figures, without its meshes.
struct TrackFrameReport {
  std::size_t frame = 0, input_frame = 0;  ///< In the run; in the input.
  std::string input;                       ///< The input frame's file.
  std::filesystem::path output;            ///< The tracked frame's file.
  bool key = false, remeshed = false;
  KeyRule rule = KeyRule::none;
  std::size_t key_frame = 0, remeshed_frame = 0;  ///< Run frames of its group's key and remeshed frame.
  std::size_t input_faces = 0, vertices = 0;
  double extreme_distance = 0.0, deform_error = 0.0, error = 0.0, error_p999 = 0.0, error_max = 0.0;
  std::size_t error_outliers = 0, uncovered = 0;
  double uncovered_patch = 0.0;
  DeformReport deform;
  double seconds = 0.0, remesh_seconds = 0.0;
  // With a texture track.
  std::filesystem::path texture;  ///< The re-baked texture's file (empty: none).
  std::string texture_source;     ///< The input frame's texture file ("embedded" for a glTF image).
  BakeReport bake;                ///< Of a re-baked frame (not the remeshed one: its own texture).
};

/// What `track_sequence` did.
struct TrackReport {
  std::vector<TrackFrameReport> frames;
  std::string units;  ///< Guessed from the reference frame (empty: unknown).
  std::size_t key_frames = 0;
  std::vector<std::filesystem::path> files;  ///< Every file written.
  double seconds = 0.0;
};

/// Tracks `sequence` and writes its frames (staged, moved into place when every frame is
/// tracked; on an error nothing is left). `on_frame` after each frame is written (a group's
/// frames at its end), `on_tracked(n)` after each frame is read and tracked. Throws Error
/// naming the frame.
TrackReport track_sequence(const Sequence& sequence, const TrackFilesOptions& options,
                           const std::function<void(const TrackFrameReport&)>& on_frame = {},
                           const std::function<void(std::size_t)>& on_tracked = {});

}  // namespace tempomesh
