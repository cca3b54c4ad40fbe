#include "tempomesh/pipeline/group_writer.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

namespace tempomesh {

std::vector<TrackedFrame> track_frame(Tracker& tracker, std::shared_ptr<const Mesh> frame, std::size_t i,
                                      std::size_t count, const std::string& name) {
  try {
    std::vector<TrackedFrame> out = tracker.push(std::move(frame));
    if (i + 1 == count)
      for (TrackedFrame& t : tracker.finish()) out.push_back(std::move(t));
    return out;
  } catch (const MeshError& e) {
    throw Error(fmt::format("frame {} ({}): {}", i, name, e.what()));
  }
}

void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit) {
  // Binomial weights over t-2..t+2, truncated at the group's ends; the key
  // (t = 0) is a sample but is not moved.
  static constexpr double kWeight[5] = {1, 4, 6, 4, 1};
  const std::size_t n = frames.size();
  if (n < 2) return;
  auto at = [&](std::size_t t) -> const std::vector<Vec3>& { return t == 0 ? key : frames[t - 1]; };
  std::vector<std::vector<Vec3>> out(n);
  for (std::size_t t = 1; t <= n; ++t) {
    const std::vector<Vec3>& self = at(t);
    std::vector<Vec3>& o = out[t - 1];
    o.resize(self.size());
    for (std::size_t v = 0; v < self.size(); ++v) {
      Vec3 sum = Vec3::Zero();
      double wsum = 0.0;
      for (int k = -2; k <= 2; ++k) {
        const long s = static_cast<long>(t) + k;
        if (s < 0 || s > static_cast<long>(n)) continue;
        const double w = kWeight[k + 2];
        sum += w * at(static_cast<std::size_t>(s))[v];
        wsum += w;
      }
      const Vec3 offset = sum / wsum - self[v];
      const Vec3& nv = normals[t - 1][v];
      const double across = offset.dot(nv);
      o[v] = self[v] + offset - (across - std::clamp(across, -normal_limit, normal_limit)) * nv;
    }
  }
  frames.swap(out);
}

StreamWriterOptions GroupWriter::with_texture(StreamWriterOptions options,
                                              const std::optional<GroupTextureOptions>& texture) {
  if (texture) {
    options.texture_codec = static_cast<std::uint32_t>(texture->video.codec);
    options.texture_width = texture->video.width;
    options.texture_height = texture->video.height;
  }
  return options;
}

GroupWriter::GroupWriter(const std::filesystem::path& path, const StreamWriterOptions& options, bool smooth,
                         const std::optional<GroupTextureOptions>& texture)
    : writer_(path, with_texture(options, texture)),
      smooth_(smooth),
      normal_limit_(kSmoothNormalShare * options.tolerance),
      texture_(texture) {
  if (texture_) {
    rate_ = std::make_unique<TextureRateControl>(texture_->video);
    BakeOptions bake = texture_->bake;
    bake.width = texture_->video.width;
    bake.height = texture_->video.height;
    baker_ = std::make_unique<GroupBaker>(bake);
  }
}

std::vector<WrittenFrame> GroupWriter::push(const TrackedFrame& t, const Mesh* captured, Image texture) {
  if (!texture_) return push(t, std::shared_ptr<const Mesh>{}, std::shared_ptr<const Image>{});
  return push(t, captured ? std::make_shared<const Mesh>(*captured) : nullptr,
              std::make_shared<const Image>(std::move(texture)));
}

std::vector<WrittenFrame> GroupWriter::push(const TrackedFrame& t, std::shared_ptr<const Mesh> captured,
                                            std::shared_ptr<const Image> texture) {
  std::vector<WrittenFrame> out;
  if (texture_ && (!captured || !texture || texture->empty()))
    throw Error("group writer: the texture track needs each frame's captured mesh and texture");
  // The input frame's tree: the tracker's, or (for the remeshed frame, which has none) built here.
  // Built only to measure (the baker builds its own tree when given none).
  std::shared_ptr<const TriangleBvh> tree = t.frame_bvh;
  if (!tree && measure_input_ && t.input && !t.input->faces.empty())
    tree = std::make_shared<const TriangleBvh>(*t.input, false);
  if (t.key) {
    out = flush();
    const WrittenFrame k = writer_.add_key(t.mesh);
    measure(k.frame, tree.get());
    key_ = t.mesh.positions;
    if (texture_) {
      // The UV layout a decoder sees: the decoded key's UVs.
      key_decoded_ = writer_.decoded_mesh();
      decoded_.push_back(key_decoded_.positions);
      key_written_ = k;
      atlas_slot_ = 0;
    } else {
      out.push_back(k);
    }
  } else {
    if (key_.empty()) throw Error("group writer: a frame before the first key frame");
    normals_.push_back(vertex_normals(t.mesh));
    positions_.push_back(t.mesh.positions);
    input_trees_.push_back(measure_input_ ? tree : nullptr);
  }
  if (texture_) {
    if (t.remeshed) atlas_slot_ = captured_.size();
    captured_.push_back(std::move(captured));
    captured_textures_.push_back(std::move(texture));
    captured_trees_.push_back(tree);  // on the same frame
  }
  return out;
}

std::vector<WrittenFrame> GroupWriter::flush() {
  std::vector<WrittenFrame> out;
  if (key_written_) out.push_back(*key_written_);
  if (positions_.empty() && !key_written_) return out;
  if (smooth_) smooth_along_surface(key_, positions_, normals_, normal_limit_);
  for (std::size_t k = 0; k < positions_.size(); ++k) {
    out.push_back(writer_.add_frame(positions_[k]));
    measure(out.back().frame, input_trees_[k].get());
    // The decoded positions: the texture fits what the decoder shows.
    if (texture_) decoded_.push_back(writer_.decoded_mesh().positions);
  }
  if (texture_) {
    // The remeshed frame's own texture (at the track's size) is the group's atlas; every
    // other frame's texture is re-baked onto it.
    std::vector<Image> pictures;
    std::vector<WrittenTexture> texture(decoded_.size());
    key_decoded_.positions = decoded_.at(atlas_slot_);
    const Image atlas = baker_->key(key_decoded_, *captured_textures_.at(atlas_slot_));
    for (std::size_t k = 0; k < decoded_.size(); ++k) {
      if (k == atlas_slot_) {
        pictures.push_back(atlas);
        continue;
      }
      WrittenTexture& w = texture[k];
      pictures.push_back(baker_->frame(decoded_[k], *captured_[k], *captured_textures_[k], &w.bake,
                                       captured_trees_[k].get()));
      w.bake_seconds = w.bake.seconds;
    }
    const auto t0 = std::chrono::steady_clock::now();
    int quantizer = 0;
    std::vector<std::vector<std::uint8_t>> packets = rate_->encode(pictures, &quantizer);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t k = 0; k < packets.size(); ++k) {
      texture[k].bytes = packets[k].size();
      texture[k].quantizer = quantizer;
      texture[k].video_seconds = seconds / static_cast<double>(packets.size());
    }
    writer_.set_texture(std::move(packets));
    for (WrittenTexture& w : texture) textures_.push_back(w);
    captured_.clear();
    captured_textures_.clear();
    captured_trees_.clear();
    decoded_.clear();
    key_written_.reset();
  }
  positions_.clear();
  normals_.clear();
  input_trees_.clear();
  return out;
}

void GroupWriter::measure(std::size_t frame, const TriangleBvh* tree) {
  if (input_distances_.size() <= frame) input_distances_.resize(frame + 1);
  if (tree && measure_input_)
    input_distances_[frame] = cloud_to_mesh(writer_.decoded_positions(), *tree).stats;
}
std::vector<WrittenFrame> GroupWriter::finish() {
  std::vector<WrittenFrame> out = flush();
  writer_.finish();
  return out;
}

}  // namespace tempomesh
