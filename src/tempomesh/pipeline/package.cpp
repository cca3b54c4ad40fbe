#include "tempomesh/pipeline/package.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/facing.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/package/package_writer.h"
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/pipeline/group_writer.h"
#include "tempomesh/pipeline/rendition.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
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

/// The run's first third of a second of tracked frames (what a player opens on), for the
/// package's front (`FrontEstimator`).
class FrontSink : public GroupSink {
 public:
  void begin(const RunSetup& setup) override {
    frames_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(setup.fps / 3.0)));
  }
  void write(const TrackedGroup& group) override {
    for (const TrackedFrame& t : group.frames)
      if (seen_++ < frames_) estimator_.add(t.mesh);
  }
  void finish() override {}
  [[nodiscard]] std::optional<Vec3> front() const { return estimator_.front(); }

 private:
  std::size_t frames_ = 0, seen_ = 0;
  FrontEstimator estimator_;
};

}  // namespace

Vec3 parse_front(const std::string& text) {
  const std::string what = fmt::format("--front {}", text);
  static const std::pair<const char*, Vec3> kAxes[] = {{"+z", Vec3::UnitZ()}, {"-z", -Vec3::UnitZ()},
                                                       {"+x", Vec3::UnitX()}, {"-x", -Vec3::UnitX()},
                                                       {"z", Vec3::UnitZ()},  {"x", Vec3::UnitX()}};
  for (const auto& [name, axis] : kAxes)
    if (text == name) return axis;
  std::vector<double> numbers;
  std::size_t at = 0;
  while (at <= text.size() && numbers.size() < 4) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size() || !std::isfinite(x))
      throw UsageError(what + ": not an axis (+z, -z, +x, -x) nor numbers x,z or x,y,z");
    numbers.push_back(x);
    at = comma + 1;
  }
  if (numbers.size() != 2 && numbers.size() != 3)
    throw UsageError(what + ": not an axis (+z, -z, +x, -x) nor numbers x,z or x,y,z");
  if (numbers.size() == 3 && numbers[1] != 0.0)
    throw UsageError(what + ": the front is horizontal (y, up, is 0)");
  const Vec3 d(numbers.front(), 0.0, numbers.back());
  if (!(d.norm() > 1e-9)) throw UsageError(what + ": a direction of length 0");
  return d.normalized();
}

void FrontEstimator::add(const Mesh& frame) {
  const FrontEstimate e = estimate_front(frame);
  if (!e.found) return;
  sum_ += e.confidence * e.front;
  weight_ += e.confidence;
}

std::optional<Vec3> FrontEstimator::front() const {
  if (!(weight_ > 0.0) || sum_.norm() < 0.5 * weight_) return std::nullopt;
  return sum_.normalized();
}

PackageReport package_sequence(const Sequence& sequence, const std::filesystem::path& dir,
                               const PackageOptions& options,
                               const std::function<void(std::size_t)>& on_frame) {
  if (options.ladder.empty()) throw Error("package: the ladder has no steps");
  std::optional<Vec3> given;
  if (options.front) {
    const Vec3 flat(options.front->x(), 0.0, options.front->z());
    if (!(flat.norm() > 1e-9)) throw Error("package: the front given is not horizontal");
    given = flat.normalized();
  }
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
  FrontSink front;
  if (!options.front) sinks.push_back(&front);
  const RunReport run = run_pipeline(sequence, options.run, sinks, {on_frame});
  std::vector<PackageRenditionStream> streams;
  streams.reserve(steps.size());
  for (const auto& s : steps) streams.push_back(s->stream());
  PackageDescription description;
  description.fps = run.setup.fps;
  description.units = run.setup.units;
  description.chunk = run.setup.chunk;
  if (given) {
    description.front = PackageManifest::Front{*given, "given"};
  } else if (const std::optional<Vec3> found = front.front()) {
    description.front = PackageManifest::Front{*found, "estimated"};
  }
  const PackageWritten written = write_package(dir, streams, description);
  const PackageManifest& m = written.manifest;
  PackageReport report;
  report.frames = m.frames;
  report.groups = m.groups.size();
  report.fps = m.fps;
  report.files = written.files;
  report.front = m.front;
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
