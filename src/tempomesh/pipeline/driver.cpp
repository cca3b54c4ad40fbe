#include "tempomesh/pipeline/driver.h"

#include "tempomesh/audio/opus.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/log.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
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

std::uint64_t frame_sample(std::uint64_t input_frame, double input_fps) {
  return static_cast<std::uint64_t>(std::llround(static_cast<double>(input_frame) * kSoundRate / input_fps));
}

StreamWriterOptions stream_options(const PipelineOptions& options, const RunSetup& setup) {
  StreamWriterOptions w;
  w.tolerance = tolerance_of(options, setup.diagonal);
  w.uv_bits = options.uv_bits;
  w.fps = setup.fps;
  w.units = setup.units;
  w.chunk = setup.chunk;
  if (setup.sound) w.sound_channels = setup.sound->channels;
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

/// The sound track's sound, at kSoundRate, checked to be one the track codes (before any
/// frame is read: a bad file is refused at once). Null without a sound track.
std::shared_ptr<const Sound> load_sound(const SoundTrackOptions& options) {
  if (options.file.empty()) return nullptr;
  Sound sound = read_sound(options.file);
  if (sound.channels > kMaxSoundChannels)
    throw Error(
        fmt::format("{}: {} channels; the sound track is mono or stereo (mix it down first, e.g. "
                    "sox IN OUT remix 1,3,5 2,4,6)",
                    options.file.string(), sound.channels));
  try {
    return std::make_shared<const Sound>(resample(sound, kSoundRate));
  } catch (const DecodeError& e) {
    throw DecodeError(fmt::format("{}: {}", options.file.string(), e.what()));
  }
}

/// Warns when the sound does not cover the frames: the part missing is silence.
void check_sound_span(const RunSetup& s, const Sequence& sequence, const SoundTrackOptions& options) {
  const double input_fps = s.fps * static_cast<double>(sequence.source_step());
  const auto first =
      s.sound_start + static_cast<std::int64_t>(frame_sample(sequence.source_frame(0), input_fps));
  const auto end =
      s.sound_start + static_cast<std::int64_t>(frame_sample(
                          sequence.source_frame(sequence.size() - 1) + sequence.source_step(), input_fps));
  const auto frames = static_cast<std::int64_t>(s.sound->frames());
  const std::string name = options.file.string();
  if (first < 0)
    warn(fmt::format("{}: the frames start {:.3f} s before the sound (--audio-offset {}): silence there",
                     name, static_cast<double>(-first) / kSoundRate, options.offset));
  if (end > frames)
    warn(fmt::format("{}: the sound ({:.3f} s) ends {:.3f} s before the frames do: padded with silence", name,
                     s.sound->seconds(), static_cast<double>(end - std::max(frames, first)) / kSoundRate));
}

/// The run's defaults, from the reference frame: the input's first frame (`first` for a
/// whole input).
RunSetup set_up(const Sequence& sequence, const Mesh& first, const PipelineOptions& options,
                std::shared_ptr<const Sound> sound) {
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
  if (sound) {
    s.sound = std::move(sound);
    s.sound_start = std::llround(options.sound.offset * kSoundRate);
    check_sound_span(s, sequence, options.sound);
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

  /// With the run's defaults: its sound track's encoder.
  void begin(const RunSetup& setup) {
    if (!setup.sound) return;
    SoundEncoderOptions o;
    o.bitrate_kbps = options_.sound.bitrate_kbps;
    sound_ = std::make_unique<SoundEncoder>(*setup.sound, o);
    sound_start_ = setup.sound_start;
    input_fps_ = setup.fps * static_cast<double>(sequence_.source_step());
  }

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
    if (sound_) {
      // The group's span of input frames (to the next group's first), in the sound.
      const std::uint64_t zero = frame_sample(sequence_.source_frame(0), input_fps_);
      const std::uint64_t a = frame_sample(group_.inputs.front().input_frame, input_fps_);
      const std::uint64_t b =
          frame_sample(group_.inputs.back().input_frame + sequence_.source_step(), input_fps_);
      if (b - a > kMaxSoundBlockSamples)
        throw Error(fmt::format(
            "frames {}-{}: a key-frame group of {:.1f} s; one with sound lasts at most {} s "
            "(a shorter --key-interval)",
            first, last, static_cast<double>(b - a) / kSoundRate, kMaxSoundBlockSamples / kSoundRate));
      group_.sound = sound_->encode(sound_start_ + static_cast<std::int64_t>(a),
                                    static_cast<std::uint32_t>(b - a), a - zero);
    }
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
  std::unique_ptr<SoundEncoder> sound_;
  std::int64_t sound_start_ = 0;
  double input_fps_ = 30.0;
};

}  // namespace

RunReport run_pipeline(const Sequence& sequence, const PipelineOptions& options,
                       const std::vector<GroupSink*>& sinks, const RunCallbacks& callbacks) {
  check_options(options);
  if (sequence.size() == 0) throw Error(fmt::format("{}: the sequence has no frames", sequence.source()));
  const auto start = Clock::now();
  std::shared_ptr<const Sound> sound = load_sound(options.sound);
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
      report.setup = set_up(sequence, *frame, options, std::move(sound));
      groups.begin(report.setup);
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
