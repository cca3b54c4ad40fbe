#include "tempomesh/pipeline/package.h"

#include "tempomesh/core/error.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/package/package_writer.h"
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/pipeline/group_writer.h"
#include "tempomesh/pipeline/rendition.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <system_error>

namespace tempomesh {
namespace {

/// A temporary folder of this process's own (made by mkdtemp: a new name, never one that
/// existed), removed with everything in it. (A run killed by a signal leaves it in the
/// system's temporary folder: the signal clean-up removes single files and empty folders.)
class TempFolder {
 public:
  TempFolder() {
    std::string name = (std::filesystem::temp_directory_path() / "tempomesh-package-XXXXXX").string();
    if (::mkdtemp(name.data()) == nullptr)
      throw IoError(fmt::format("{}: cannot make a temporary folder ({})", name, std::strerror(errno)));
    path_ = name;
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// One rendition of the ladder: the run's groups, at a coarser key when its key ratio is
/// below 1 (pipeline/rendition.h), coded into a stream of their own.
class RenditionSink : public GroupSink {
 public:
  RenditionSink(std::filesystem::path stream, const Rendition& step, const PipelineOptions& run,
                std::filesystem::path package)
      : stream_(std::move(stream)),
        step_(step),
        options_(rendition_options(run, step)),
        package_(std::move(package)) {}

  void begin(const RunSetup& setup) override {
    // Key frames without a texture track name their texture relative to the package's folder
    // (where its readers look), not this temporary stream's.
    writer_ = std::make_unique<GroupWriter>(stream_, options_, setup, package_);
    writer_->measure_input(false);  // the package reports no distances
  }

  void write(const TrackedGroup& group) override {
    if (step_.key_ratio >= 1.0) {
      (void)writer_->write(group);
      return;
    }
    TrackedGroup coarse;
    coarse.inputs = group.inputs;
    coarse.remeshed = group.remeshed;
    coarse.sound = group.sound;
    for (const TrackedFrame& t : group.frames) {
      TrackedFrame r = t;
      if (t.key) {
        RemeshOptions ro = options_.track.remesh;
        ro.target_edge = 0.0;
        ro.target_vertices = 0;
        ro.target_ratio = step_.key_ratio;
        map_ = std::make_unique<RenditionMap>(t.mesh, ro);
      }
      r.mesh = map_->key();
      if (!t.key) r.mesh.positions = map_->positions(t.mesh.positions);
      coarse.frames.push_back(std::move(r));
    }
    (void)writer_->write(coarse);
  }

  void finish() override { writer_->finish(); }

  [[nodiscard]] PackageRenditionStream stream() const { return {stream_, ladder_step_text(step_)}; }

 private:
  std::filesystem::path stream_;
  Rendition step_;
  PipelineOptions options_;
  std::filesystem::path package_;
  std::unique_ptr<GroupWriter> writer_;
  std::unique_ptr<RenditionMap> map_;
};

}  // namespace

PackageReport package_sequence(const Sequence& sequence, const std::filesystem::path& dir,
                               const PackageOptions& options,
                               const std::function<void(std::size_t)>& on_frame) {
  if (options.ladder.empty()) throw Error("package: the ladder has no steps");
  const TempFolder temp;
  std::vector<std::unique_ptr<RenditionSink>> steps;
  std::vector<GroupSink*> sinks;
  steps.reserve(options.ladder.size());
  sinks.reserve(options.ladder.size());
  for (std::size_t k = 0; k < options.ladder.size(); ++k) {
    steps.push_back(std::make_unique<RenditionSink>(temp.path() / (rendition_id(k) + ".tmv"),
                                                    options.ladder[k], options.run, dir));
    sinks.push_back(steps.back().get());
  }
  const RunReport run = run_pipeline(sequence, options.run, sinks, {on_frame});
  std::vector<PackageRenditionStream> streams;
  streams.reserve(steps.size());
  for (const auto& s : steps) streams.push_back(s->stream());
  PackageDescription description;
  description.fps = run.setup.fps;
  description.units = run.setup.units;
  description.chunk = run.setup.chunk;
  const PackageWritten written = write_package(dir, streams, description);
  const PackageManifest& m = written.manifest;
  PackageReport report;
  report.frames = m.frames;
  report.groups = m.groups.size();
  report.fps = m.fps;
  report.files = written.files;
  for (const PackageManifest::Rendition& r : m.renditions) {
    RenditionReport rr;
    rr.tolerance = r.tolerance;
    rr.texture_width = r.texture_width;
    rr.texture_height = r.texture_height;
    for (const PackageFile& f : r.geometry) rr.geometry_bytes += f.bytes;
    for (const PackageFile& f : r.texture_files) rr.texture_bytes += f.bytes;
    double key_vertices = 0.0;
    for (const std::uint64_t v : r.group_key_vertices) key_vertices += static_cast<double>(v);
    rr.key_vertices = key_vertices / static_cast<double>(r.group_key_vertices.size());
    report.renditions.push_back(rr);
  }
  report.seconds = run.seconds;
  return report;
}

bool finished_package(const std::filesystem::path& dir, const Sequence& chunk,
                      const PackageOptions& options) {
  try {
    const PackageManifest m = read_manifest(dir / kManifestName);
    if (!m.chunk.has_value() || m.chunk != chunk_info(chunk) || m.frames != chunk.size() ||
        m.renditions.size() != options.ladder.size())
      return false;
    const TextureTrackOptions& texture = options.run.texture;
    for (std::size_t k = 0; k < options.ladder.size(); ++k) {
      const PackageManifest::Rendition& r = m.renditions[k];
      if (r.ladder_step != ladder_step_text(options.ladder[k]) || r.texture != texture.enabled ||
          (texture.enabled && r.texture_codec != video_codec_name(texture.codec)))
        return false;
      for (const auto* files : {&r.geometry, &r.texture_files})
        for (const PackageFile& f : *files) {
          std::error_code ec;
          if (std::filesystem::file_size(dir / f.url, ec) != f.bytes || ec) return false;
        }
    }
    return true;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace tempomesh
