#include "tempomesh/io/glb_writer.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/log.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>

#include <algorithm>
#include <memory>

namespace tempomesh {
namespace {

/// A PNG or JPEG file's bytes as a glTF image (embedded as they are); IoError otherwise.
GlbImage glb_image(std::shared_ptr<const std::string> bytes, const std::string& name) {
  if (bytes->rfind("\x89PNG", 0) == 0) return {std::move(bytes), "image/png"};
  if (bytes->rfind("\xff\xd8", 0) == 0) return {std::move(bytes), "image/jpeg"};
  throw IoError(fmt::format("{}: not a PNG or JPEG", name));
}

}  // namespace

std::string glb_file_name(std::size_t frame) { return fmt::format("{:05}.glb", frame); }

std::vector<std::filesystem::path> glb_group_files(const std::filesystem::path& folder,
                                                   const std::vector<FrameGroup>& groups, std::size_t first,
                                                   std::size_t last, std::size_t every) {
  std::vector<std::filesystem::path> files;
  for (const FrameGroup& g : groups) {
    std::size_t f = std::max(first, g.first_frame);
    const std::size_t end = std::min(last, g.first_frame + g.frames - 1);
    if (const std::size_t r = (f - first) % every; r != 0) f += every - r;
    if (f <= end && g.first_frame <= last) files.push_back(folder / glb_file_name(f));
  }
  return files;
}

double metres_per_unit(const std::string& units) {
  if (units == "mm") return 0.001;
  if (units == "cm") return 0.01;
  if (units == "m") return 1.0;
  if (units == "in") return 0.0254;
  if (units == "ft") return 0.3048;
  return 0.0;
}

GlbFramesWriter::GlbFramesWriter(GlbWriterOptions options, OutputSet& outputs,
                                 std::vector<std::string>& warnings)
    : o_(std::move(options)), outputs_(outputs), warnings_(warnings) {
  options_.layout = o_.layout.value_or(o_.texture_track ? GlbLayout::frames : GlbLayout::morph);
  if (options_.layout == GlbLayout::morph && o_.texture_track && o_.pictures)
    warnings_.push_back(fmt::format(
        "{}: the morph layout holds one texture per group, its first frame's (--glb-layout frames "
        "keeps every frame's)",
        o_.input));
  options_.fps = o_.fps;
  options_.quantize = o_.quantize;
  options_.position_bits = o_.position_bits;
  options_.meshopt = o_.meshopt;
  outputs_.make_folder(o_.file.empty() ? o_.folder : o_.file.parent_path());
}

void GlbFramesWriter::begin_group(const FrameGroup& group) {
  if (current_) done();
  if (units_known_) return;
  // glTF is in metres: the stream's unit (the first group's names it), or the option's.
  const std::string units = o_.units.empty() ? group.units : o_.units;
  options_.metres_per_unit = metres_per_unit(units);
  if (options_.metres_per_unit == 0.0) {
    warnings_.push_back(fmt::format(
        "{}: {} unit, so the glTF takes its coordinates as metres (--units mm, cm, m, in or ft says "
        "what they are)",
        o_.input, units.empty() || units == "unknown" ? std::string("no") : "an unknown " + units));
    options_.metres_per_unit = 1.0;
  }
  units_known_ = true;
}

void GlbFramesWriter::frame(std::size_t frame, const Mesh& mesh, const Image* picture) {
  if (!current_) {
    current_ = GlbGroup{};
    current_->mesh.faces = mesh.faces;
    current_->mesh.uvs = mesh.uvs;
    current_->mesh.uv_faces = mesh.uv_faces;
    if (o_.pictures && !o_.texture_track) key_texture(mesh);
  } else if (mesh.faces != current_->mesh.faces || mesh.positions.size() != current_->frames[0].size()) {
    throw DecodeError(fmt::format("{}: frame {} does not have its group's connectivity", o_.input, frame));
  }
  current_->frames.push_back(mesh.positions);
  current_->frame_numbers.push_back(frame);
  if (picture && o_.pictures && (options_.layout == GlbLayout::frames || current_->pictures.empty()))
    current_->pictures.push_back(
        {std::make_shared<const std::string>(encode_jpeg(*picture, o_.jpeg_quality)), "image/jpeg"});
}

void GlbFramesWriter::finish() {
  if (current_) done();
  if (!o_.file.empty() && !groups_.empty()) write(o_.file, groups_);
}

void GlbFramesWriter::done() {
  GlbGroup g = std::move(*current_);
  current_.reset();
  if (!o_.file.empty()) {
    groups_.push_back(std::move(g));
    return;
  }
  const std::filesystem::path path = o_.folder / glb_file_name(g.frame_numbers[0]);
  write(path, {std::move(g)});
}

void GlbFramesWriter::write(const std::filesystem::path& path, const std::vector<GlbGroup>& groups) {
  GlbFileReport f;
  try {
    f.result = encode_glb(groups, options_);
  } catch (const MeshError& e) {
    throw Error(fmt::format("{}: {}", path.string(), e.what()));
  }
  outputs_.write(path, f.result.bytes);
  f.bytes = f.result.bytes.size();
  f.result.bytes.clear();
  f.result.bytes.shrink_to_fit();
  note(fmt::format("decode: {} frames -> {} ({} bytes)", f.result.frames, path.string(), f.bytes));
  f.file = path;
  f.layout = options_.layout;
  f.meshopt = options_.meshopt;
  f.quantized = options_.quantize;
  f.first_frame = groups.front().frame_numbers.front();
  files_.push_back(std::move(f));
}

void GlbFramesWriter::key_texture(const Mesh& mesh) {
  if (mesh.texture_path.empty() && !mesh.texture_data) return;
  auto it = key_files_.find(mesh.texture_path);
  if (it == key_files_.end()) {
    std::optional<GlbImage> image;
    try {
      if (mesh.texture_data) {
        image = glb_image(mesh.texture_data, "the key frame's embedded texture");
      } else if (o_.remote) {
        throw IoError(fmt::format("{}: a packaged stream's key frame textures are not fetched over HTTP",
                                  mesh.texture_path));
      } else {
        std::filesystem::path file(mesh.texture_path);
        if (file.is_relative() && !o_.texture_folder.empty()) file = o_.texture_folder / file;
        image = glb_image(std::make_shared<const std::string>(read_regular_file(file)), file.string());
      }
    } catch (const Error& e) {
      warnings_.push_back(
          fmt::format("{}: the key frames' texture is left out of the glTF ({})", o_.input, e.what()));
    }
    it = key_files_.emplace(mesh.texture_path, image).first;
  }
  if (it->second) current_->pictures.push_back(*it->second);
}

}  // namespace tempomesh
