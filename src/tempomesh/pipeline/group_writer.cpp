#include "tempomesh/pipeline/group_writer.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/track/smooth.h"

#include <chrono>

namespace tempomesh {

GroupPictures bake_group(GroupBaker& baker, Mesh layout, const std::vector<std::vector<Vec3>>& positions,
                         const TrackedGroup& group) {
  const std::size_t n = group.frames.size();
  if (positions.size() != n || group.inputs.size() != n || group.remeshed >= n)
    throw Error("bake_group: the group's frames, inputs and positions differ in number");
  for (const GroupInput& in : group.inputs)
    if (!in.texture || in.texture->empty()) throw Error("bake_group: every frame needs its own texture");
  GroupPictures out;
  out.pictures.reserve(n);
  out.reports.resize(n);
  layout.positions = positions[group.remeshed];
  const Image atlas = baker.key(layout, *group.inputs[group.remeshed].texture);
  for (std::size_t k = 0; k < n; ++k) {
    if (k == group.remeshed) {
      out.pictures.push_back(atlas);
      continue;
    }
    out.pictures.push_back(baker.frame(positions[k], *group.frames[k].input, *group.inputs[k].texture,
                                       &out.reports[k], group.frames[k].frame_bvh.get()));
  }
  return out;
}

namespace {

StreamWriterOptions with_folder(StreamWriterOptions options, const std::filesystem::path& folder) {
  options.texture_folder = folder;
  return options;
}

}  // namespace

GroupWriter::GroupWriter(const std::filesystem::path& path, const PipelineOptions& options,
                         const RunSetup& setup, const std::filesystem::path& texture_folder)
    : writer_(path, with_folder(stream_options(options, setup), texture_folder)),
      smooth_(options.smooth_motion),
      normal_limit_(kSmoothNormalShare * tolerance_of(options, setup.diagonal)),
      lag_bound_(kLagTolerances * tolerance_of(options, setup.diagonal)) {
  if (!options.texture.enabled) return;
  const StreamWriterOptions w = stream_options(options, setup);
  VideoEncoderOptions v;
  v.codec = options.texture.codec;
  v.width = w.texture_width;
  v.height = w.texture_height;
  v.fps = setup.fps;
  v.bitrate_kbps = options.texture.bitrate_kbps;
  v.quantizer = options.texture.quantizer;
  v.speed = options.texture.speed;
  video_ = v;
  rate_ = std::make_unique<TextureRateControl>(v);
  BakeOptions bake = options.texture.bake;
  bake.width = v.width;
  bake.height = v.height;
  baker_ = std::make_unique<GroupBaker>(bake);
}

std::vector<WrittenFrame> GroupWriter::write(const TrackedGroup& group) {
  if (group.frames.empty()) return {};
  if (!group.frames.front().key) throw Error("group writer: a group must start with its key frame");
  // The input frame's tree: the tracker's, or (for the remeshed frame, which has none) built
  // here to measure the decoded frame against its input.
  const auto tree_of = [&](const TrackedFrame& t) -> std::shared_ptr<const TriangleBvh> {
    if (t.frame_bvh || !measure_input_ || !t.input || t.input->faces.empty()) return t.frame_bvh;
    return std::make_shared<const TriangleBvh>(*t.input, false);
  };
  std::vector<WrittenFrame> out;
  const TrackedFrame& key = group.frames.front();
  out.push_back(writer_.add_key(key.mesh));
  if (group.sound) writer_.set_sound(*group.sound);
  measure(out.back().frame, tree_of(key).get());
  // With a texture track, the decoded frames (the layout a decoder sees, in its vertex order).
  Mesh decoded_key;
  std::vector<std::vector<Vec3>> decoded;
  if (video_) {
    decoded_key = writer_.decoded_mesh();
    decoded.push_back(decoded_key.positions);
  }
  std::vector<std::vector<Vec3>> positions, normals;
  for (std::size_t k = 1; k < group.frames.size(); ++k) {
    normals.push_back(vertex_normals(group.frames[k].mesh));
    positions.push_back(group.frames[k].mesh.positions);
  }
  if (smooth_) smooth_along_surface(key.mesh.positions, positions, normals, normal_limit_);
  for (std::size_t k = 0; k < positions.size(); ++k) {
    out.push_back(writer_.add_frame(positions[k]));
    measure(out.back().frame, tree_of(group.frames[k + 1]).get());
    if (video_) decoded.push_back(writer_.decoded_mesh().positions);  // the texture fits what a decoder shows
  }
  if (video_) {
    if (group.inputs.size() != group.frames.size())
      throw Error("group writer: the texture track needs each frame's input and texture");
    const GroupPictures baked = bake_group(*baker_, std::move(decoded_key), decoded, group);
    const auto t0 = std::chrono::steady_clock::now();
    int quantizer = 0;
    std::vector<std::vector<std::uint8_t>> packets = rate_->encode(baked.pictures, &quantizer);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t k = 0; k < packets.size(); ++k) {
      WrittenTexture w;
      w.bake = baked.reports[k];
      w.bake_seconds = w.bake.seconds;
      w.bytes = packets[k].size();
      w.quantizer = quantizer;
      w.video_seconds = seconds / static_cast<double>(packets.size());
      textures_.push_back(w);
    }
    writer_.set_texture(std::move(packets));
  }
  return out;
}

void GroupWriter::measure(std::size_t frame, const TriangleBvh* tree) {
  if (input_distances_.size() <= frame) {
    input_distances_.resize(frame + 1);
    lagging_.resize(frame + 1);
  }
  if (tree && measure_input_) {
    const CloudToMesh c = cloud_to_mesh(writer_.decoded_positions(), *tree);
    input_distances_[frame] = c.stats;
    lagging_[frame] = share_beyond(c.distances, lag_bound_);
  }
}

void GroupWriter::finish() { writer_.finish(); }

}  // namespace tempomesh
