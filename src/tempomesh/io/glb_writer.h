// Decoded frames as glTF 2.0 binaries (`tempomesh decode --format glb`, `tempomesh export`):
// the frames gathered into their key-frame groups (each group's connectivity and UVs once,
// every frame's positions, its pictures) and written by `encode_glb` (io/glb_export.h), one
// file per group or one for all.
#pragma once

#include "tempomesh/io/frame_writer.h"
#include "tempomesh/io/glb_export.h"

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `GlbFramesWriter`.
struct GlbWriterOptions {
  /// One file holding every group (export), or, when empty, one per group in `folder`
  /// (`NNNNN.glb`, named by its first written frame).
  std::filesystem::path file;
  std::filesystem::path folder;
  /// The layout; none: `frames` when the frames come with pictures, else `morph`.
  std::optional<GlbLayout> layout;
  bool texture_track = false;  ///< The frames come with pictures from a texture track.
  bool pictures = true;        ///< Embed the pictures (as JPEG), or the key frames' texture files.
  int jpeg_quality = 90;
  double fps = 30.0;  ///< Of the frames written.
  std::string units;  ///< The coordinates' unit when the stream names none or the wrong one.
  bool quantize = true;
  int position_bits = 16;
  bool meshopt = false;
  /// Where the key frames' relative texture names are found (a package's folder; empty: as
  /// named); `remote`: not at all (a package over HTTP).
  std::filesystem::path texture_folder;
  bool remote = false;
  std::string input;  ///< Names the input in warnings.
};

/// One glTF file written.
struct GlbFileReport {
  std::filesystem::path file;
  GlbLayout layout = GlbLayout::frames;
  bool meshopt = false, quantized = true;
  std::size_t first_frame = 0;
  std::size_t bytes = 0;  ///< Of the file.
  GlbResult result;       ///< What `encode_glb` wrote (its bytes released).
};

/// Decoded frames to glTF, group by group.
class GlbFramesWriter : public FrameWriter {
 public:
  /// Writes into `outputs` (which the caller commits); what it could not do as asked goes to
  /// `warnings` (a unit it does not know, a texture it cannot read).
  GlbFramesWriter(GlbWriterOptions options, OutputSet& outputs, std::vector<std::string>& warnings);
  void begin_group(const FrameGroup& group) override;
  void frame(std::size_t frame, const Mesh& mesh, const Image* picture) override;
  void finish() override;
  [[nodiscard]] GlbLayout layout() const { return options_.layout; }
  [[nodiscard]] const std::vector<GlbFileReport>& files() const { return files_; }

 private:
  void done();
  void write(const std::filesystem::path& path, const std::vector<GlbGroup>& groups);
  void key_texture(const Mesh& mesh);

  GlbWriterOptions o_;
  OutputSet& outputs_;
  std::vector<std::string>& warnings_;
  GlbOptions options_;
  bool units_known_ = false;
  std::optional<GlbGroup> current_;
  std::vector<GlbGroup> groups_;  // for one file
  std::map<std::string, std::optional<GlbImage>> key_files_;
  std::vector<GlbFileReport> files_;
};

/// The file of the group whose first written frame is `frame`: "00012.glb".
std::string glb_file_name(std::size_t frame);

/// The files a `GlbFramesWriter` writes into `folder` (one per group) for `groups` when frames
/// [first, last] of them are read, every `every`-th from `first`: one per group with a frame
/// kept, named by its first; for a run's check of its outputs.
std::vector<std::filesystem::path> glb_group_files(const std::filesystem::path& folder,
                                                   const std::vector<FrameGroup>& groups, std::size_t first,
                                                   std::size_t last, std::size_t every);

/// Metres per unit of `units` ("mm", "cm", "m", "in", "ft"); 0 for any other (or none).
double metres_per_unit(const std::string& units);

}  // namespace tempomesh
