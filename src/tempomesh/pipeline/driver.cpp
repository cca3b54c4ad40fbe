#include "tempomesh/pipeline/driver.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>

#include <chrono>
#include <limits>

namespace tempomesh {

std::optional<ChunkInfo> chunk_info(const Sequence& sequence) {
  if (!sequence.selected()) return std::nullopt;
  if (sequence.source_size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("{}: too many frames for a stream", sequence.source()));
  return ChunkInfo{static_cast<std::uint32_t>(sequence.source_frame(0)),
                   static_cast<std::uint32_t>(sequence.source_step()),
                   static_cast<std::uint32_t>(sequence.source_size())};
}

StreamWriterOptions stream_options(const PipelineOptions& options, const RunSetup& setup) {
  StreamWriterOptions w;
  w.tolerance = tolerance_of(options, setup.diagonal);
  w.uv_bits = options.uv_bits;
  w.fps = setup.fps;
  w.units = setup.units;
  w.chunk = setup.chunk;
  if (options.texture.enabled) {
    const auto [width, height] = atlas_size(options.texture.size, setup.texture_width, setup.texture_height);
    w.texture_codec = static_cast<std::uint32_t>(options.texture.codec);
    w.texture_width = width;
    w.texture_height = height;
  }
  return w;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The error of a frame that has no texture for the texture track.
Error no_texture(const Sequence& sequence, std::size_t i) {
  return Error(fmt::format(
      "frame {} ({}): no texture to re-bake for the texture track (name the textures with --textures)", i,
      sequence.frame_name(i)));
}

/// The run's defaults, from the reference frame: the input's first frame (`first` for a
/// whole input).
RunSetup set_up(const Sequence& sequence, const Mesh& first, const PipelineOptions& options) {
  RunSetup s;
  s.frames = sequence.size();
  const Mesh source_first = sequence.selected() ? sequence.load_source(0) : Mesh{};
  const Mesh& reference = sequence.selected() ? source_first : first;
  s.diagonal = bounding_box(reference).diagonal();
  s.units = guess_units(s.diagonal);
  if (s.units == "unknown") s.units.clear();
  s.fps = options.fps > 0 ? options.fps : sequence.fps() > 0 ? sequence.fps() : 30.0;
  s.chunk = chunk_info(sequence);
  if (options.texture.enabled) {
    if (!first.has_texture()) throw no_texture(sequence, 0);
    const Image texture = reference.has_texture() ? load_texture(reference, sequence.source())
                                                  : load_texture(first, sequence.frame_name(0));
    s.texture_width = texture.width;
    s.texture_height = texture.height;
  }
  return s;
}

/// Frames out of the tracker into groups: a group ends where the next key frame starts,
/// and (with the centred placement, which hands frames over a group at a time) where a
/// batch ends.
class GroupAssembler {
 public:
  GroupAssembler(const Sequence& sequence, const PipelineOptions& options,
                 const std::vector<GroupSink*>& sinks, const std::vector<double>& read_seconds,
                 RunReport& report)
      : sequence_(sequence), options_(options), sinks_(sinks), read_seconds_(read_seconds), report_(report) {}

  void add(TrackedFrame&& t) {
    if (t.key && !group_.frames.empty()) flush();
    const std::size_t i = t.frame;
    GroupInput in{sequence_.frame_name(i), sequence_.source_frame(i), read_seconds_.at(i), nullptr};
    if (options_.texture.enabled) {
      if (!t.input->has_texture()) throw no_texture(sequence_, i);
      in.texture = std::make_shared<const Image>(load_texture(*t.input, in.name));
    }
    if (t.remeshed) group_.remeshed = group_.frames.size();
    group_.frames.push_back(std::move(t));
    group_.inputs.push_back(std::move(in));
  }

  /// Hands the group gathered so far to the sinks.
  void flush() {
    if (group_.frames.empty()) return;
    const std::size_t first = group_.frames.front().frame, last = group_.frames.back().frame;
    for (GroupSink* sink : sinks_) {
      try {
        sink->write(group_);
      } catch (const MeshError& e) {
        throw Error(
            fmt::format("frames {}-{} ({} ...): {}", first, last, group_.inputs.front().name, e.what()));
      }
    }
    report_.groups += 1;
    report_.key_frames += 1;
    group_ = TrackedGroup{};
  }

 private:
  const Sequence& sequence_;
  const PipelineOptions& options_;
  const std::vector<GroupSink*>& sinks_;
  const std::vector<double>& read_seconds_;
  RunReport& report_;
  TrackedGroup group_;
};

}  // namespace

RunReport run_pipeline(const Sequence& sequence, const PipelineOptions& options,
                       const std::vector<GroupSink*>& sinks, const RunCallbacks& callbacks) {
  check_options(options);
  if (sequence.size() == 0) throw Error(fmt::format("{}: the sequence has no frames", sequence.source()));
  const auto start = Clock::now();
  RunReport report;
  Tracker tracker(options.track);
  std::vector<double> read_seconds(sequence.size());
  GroupAssembler groups(sequence, options, sinks, read_seconds, report);
  FrameReader reader(sequence);  // the next frames read while the tracker works
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    double read = 0.0;
    std::shared_ptr<const Mesh> frame = reader.next(&read);
    const auto t0 = Clock::now();
    if (i == 0) {
      report.setup = set_up(sequence, *frame, options);
      for (GroupSink* sink : sinks) sink->begin(report.setup);
    }
    read_seconds[i] = read + seconds_since(t0);
    std::vector<TrackedFrame> tracked;
    try {
      tracked = tracker.push(std::move(frame));
      if (i + 1 == sequence.size())
        for (TrackedFrame& t : tracker.finish()) tracked.push_back(std::move(t));
    } catch (const MeshError& e) {
      throw Error(fmt::format("frame {} ({}): {}", i, sequence.frame_name(i), e.what()));
    }
    for (TrackedFrame& t : tracked) groups.add(std::move(t));
    if (options.track.key_placement == KeyPlacement::centre) groups.flush();
    if (callbacks.on_frame) callbacks.on_frame(i + 1);
  }
  groups.flush();
  for (GroupSink* sink : sinks) sink->finish();
  report.seconds = seconds_since(start);
  return report;
}

}  // namespace tempomesh
