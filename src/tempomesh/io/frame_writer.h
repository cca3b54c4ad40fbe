// Where decoded frames go: the read side's outputs behind one interface. A source of decoded
// frames (pipeline/source.h) hands them over group by group, in order; a writer turns them
// into files, all staged in an OutputSet that the caller commits when the whole run
// succeeded. The writers: numbered OBJ/PLY frames with their pictures (`MeshFramesWriter`,
// here) and glTF binaries (`GlbFramesWriter`, io/glb_writer.h); a new output format is
// another `FrameWriter`.
#pragma once

#include "tempomesh/core/files.h"
#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/io/frame_files.h"

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace tempomesh {

/// The key-frame group that the next frames belong to.
struct FrameGroup {
  std::size_t index = 0;        ///< Of the group in its stream or package.
  std::size_t first_frame = 0;  ///< Its first frame's number.
  std::size_t frames = 0;
  double tolerance =
      0.0;            ///< Its stream's: the largest distance of a decoded vertex from the encoder's input.
  std::string units;  ///< Its stream's ("mm", ...; may be empty).
};

/// Where decoded frames go.
class FrameWriter {
 public:
  virtual ~FrameWriter() = default;
  /// Before the frames of each group.
  virtual void begin_group(const FrameGroup& group) { (void)group; }
  /// Frame `frame` as decoded (valid during the call), with its picture from the texture track
  /// (null without one).
  virtual void frame(std::size_t frame, const Mesh& mesh, const Image* picture) = 0;
  /// After the last frame: what is held is written.
  virtual void finish() {}
};

/// Options for `MeshFramesWriter`.
struct MeshFramesOptions {
  std::filesystem::path folder;  ///< Frame N as `folder/NNNNN.obj` (and its `.mtl`) or `.ply`.
  FrameFormat format = FrameFormat::obj;
  /// Each frame's picture as `folder/NNNNN.png`, named by its MTL relative to it (the folder
  /// can be moved); PLY frames take no picture.
  bool pictures = true;
  /// Texture files that decoded frames name (a stream without a texture track) to copy beside
  /// them: from the name a frame carries to the copy (`texture_copies`).
  std::map<std::string, std::filesystem::path> texture_copies;
};

/// Decoded frames as numbered OBJ or PLY files: each coordinate to a hundredth of its stream's
/// tolerance, texture coordinates to a quarter of the finest UV grid the codec codes over the
/// frame's UV range (`decoded_write_options`).
class MeshFramesWriter : public FrameWriter {
 public:
  /// Writes into `outputs` (which the caller commits); the texture copies at once.
  MeshFramesWriter(MeshFramesOptions options, OutputSet& outputs);
  void begin_group(const FrameGroup& group) override { tolerance_ = group.tolerance; }
  void frame(std::size_t frame, const Mesh& mesh, const Image* picture) override;

 private:
  MeshFramesOptions o_;
  OutputSet& outputs_;
  double tolerance_ = 0.0;
};

/// Where `textures` (files that decoded frames name) are copied into `folder`: each under its
/// own file name (`_2`, `_3` ... on a clash); none that already lies there.
std::map<std::string, std::filesystem::path> texture_copies(
    const std::vector<std::filesystem::path>& textures, const std::filesystem::path& folder);

/// The files `MeshFramesWriter` writes for frame `frame`: `NNNNN.obj` and its `.mtl` (and with
/// `picture` `NNNNN.png`), or `NNNNN.ply`; for a run's check of its outputs.
std::vector<std::filesystem::path> mesh_frame_files(const std::filesystem::path& folder, std::size_t frame,
                                                    FrameFormat format, bool picture);

}  // namespace tempomesh
