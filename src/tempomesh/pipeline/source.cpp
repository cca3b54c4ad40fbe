#include "tempomesh/pipeline/source.h"

#include "tempomesh/audio/opus.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/subdivide.h"
#include "tempomesh/package/package_reader.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <system_error>

namespace tempomesh {

bool is_package(const std::string& input) {
  const std::filesystem::path p(input);
  std::error_code ec;
  return input.rfind("http://", 0) == 0 || p.filename() == kManifestName ||
         (std::filesystem::is_directory(p, ec) && std::filesystem::exists(p / kManifestName, ec));
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// Whether `e` says a group's file is damaged or (a package's) missing: what `skip_damaged`
/// leaves out of the sound.
bool damaged_or_missing(const Error& e) {
  return dynamic_cast<const DecodeError*>(&e) != nullptr || dynamic_cast<const IoError*>(&e) != nullptr;
}

}  // namespace

struct FrameSource::Impl {
  SourceOptions o;
  SourceInfo info;
  std::optional<StreamReader> stream;    // a .tmv
  std::optional<PackageReader> package;  // a package

  void open_stream(const std::string& input) {
    stream.emplace(StreamReader::open(input));
    const StreamInfo& h = stream->info();
    info.frames = h.frames;
    info.fps = h.fps;
    info.units = h.units;
    info.tolerance = h.tolerance;
    info.texture = h.has_texture();
    info.texture_codec = h.texture.codec;
    info.texture_width = h.texture.width;
    info.texture_height = h.texture.height;
    info.sound = h.sound;
    for (std::size_t i = 0; i < stream->segments().size(); ++i) {
      const SegmentInfo& s = stream->segments()[i];
      info.groups.push_back({i, s.first_frame, s.frames, h.tolerance, h.units});
    }
    info.folder = std::filesystem::path(input).parent_path();
  }

  void open_package(const std::string& input) {
    package.emplace(PackageReader::open(input));
    info.package = true;
    info.remote = input.rfind("http://", 0) == 0;
    if (!info.remote) info.folder = manifest_path(input).parent_path();
    choose(o.rendition);
  }

  /// A package's rendition `k`: its tolerance and texture track.
  void choose(std::size_t k) {
    const PackageManifest& m = package->manifest();
    if (k >= m.renditions.size())
      throw Error(
          fmt::format("--rendition {}: {} has renditions 0 to {}", k, info.name, m.renditions.size() - 1));
    o.rendition = k;
    const PackageManifest::Rendition& r = m.renditions[k];
    info.frames = m.frames;
    info.fps = m.fps;
    info.units = m.units;
    info.tolerance = r.tolerance;
    info.texture = r.texture;
    info.texture_codec = r.texture ? static_cast<std::uint32_t>(*parse_video_codec(r.texture_codec)) : 0;
    info.texture_width = r.texture_width;
    info.texture_height = r.texture_height;
    info.groups.clear();
    for (std::size_t g = 0; g < m.groups.size(); ++g)
      info.groups.push_back({g, m.groups[g].first_frame, m.groups[g].frames, r.tolerance, m.units});
    info.renditions = m.renditions.size();
    info.rendition = r.id;
    info.sound = {};
    if (m.sound) {
      info.sound.codec = kSoundCodecOpus;
      info.sound.channels = m.sound->channels;
      info.sound.rate = m.sound->rate;
      for (const PackageFile& f : m.sound->files) info.sound.bytes += f.bytes;
    }
  }

  /// The track sample where frame `frame` starts by its time (a block's own first sample is exact).
  [[nodiscard]] std::uint64_t time_sample(std::size_t frame) const {
    return static_cast<std::uint64_t>(std::llround(static_cast<double>(frame) * kSoundRate / info.fps));
  }

  /// Where group `g`'s sound starts in the track: as its block says, else (a block lost) at
  /// its first frame's time.
  [[nodiscard]] std::uint64_t group_sample(const FrameGroup& g) const {
    if (stream) {
      const SegmentInfo& s = stream->segments()[g.index];
      if (s.sound_bytes != 0) return s.sound_first_sample;
    }
    return time_sample(g.first_frame);
  }

  /// The part of group `g`'s `samples` samples that frames [first, last] span: [lo, hi).
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> clip(const FrameGroup& g, std::uint64_t samples,
                                                             std::size_t first, std::size_t last) const {
    // Offsets from the group's start by the frames' times (round(f r) - round(a r), the same
    // however the group lies).
    const auto at = [&](std::size_t frame) {
      return std::min<std::uint64_t>(samples, time_sample(frame) - time_sample(g.first_frame));
    };
    const std::uint64_t lo = first > g.first_frame ? at(first) : 0;
    const std::uint64_t hi = last + 1 < g.first_frame + g.frames ? at(last + 1) : samples;
    return {lo, std::max(lo, hi)};
  }

  /// The samples group `g` holds (as its block says; else its frames' span).
  [[nodiscard]] std::uint64_t group_samples(const FrameGroup& g) const {
    if (stream) {
      const SegmentInfo& s = stream->segments()[g.index];
      if (s.sound_bytes != 0) return s.sound_samples;
    }
    return time_sample(g.first_frame + g.frames) - time_sample(g.first_frame);
  }

  /// Decodes group `g`'s sound into `out` (which starts at track sample `start`), its part in
  /// frames [first, last].
  void read_sound(const FrameGroup& g, std::size_t first, std::size_t last, std::uint64_t start, Sound& out) {
    const std::string what =
        fmt::format("{}: group {} ({})'s sound", info.name, g.index,
                    g.frames == 1 ? fmt::format("frame {}", g.first_frame)
                                  : fmt::format("frames {}-{}", g.first_frame, g.first_frame + g.frames - 1));
    const SegmentSound sound = stream ? stream->segment_sound(g.index) : package->fetch_sound(g.index);
    const std::vector<float> samples = decode_segment_sound(sound, what);
    auto [lo, hi] = clip(g, sound.samples, first, last);
    const auto channels = static_cast<std::size_t>(out.channels);
    // (A package's first group's start is taken from its frames' time, which may round a
    // sample from where its block puts it: what lies before the range's start is left out.)
    if (sound.first_sample + lo < start) lo = std::min(hi, start - sound.first_sample);
    const std::uint64_t at = sound.first_sample + lo;
    const std::size_t offset = static_cast<std::size_t>(at - start) * channels;
    const std::size_t n =
        std::min<std::size_t>(static_cast<std::size_t>(hi - lo) * channels,
                              out.samples.size() > offset ? out.samples.size() - offset : 0);
    std::copy_n(samples.begin() + static_cast<std::ptrdiff_t>(lo * channels), n,
                out.samples.begin() + static_cast<std::ptrdiff_t>(offset));
  }

  /// The groups holding frames of [first, last].
  [[nodiscard]] std::vector<const FrameGroup*> groups_of(std::size_t first, std::size_t last) const {
    std::vector<const FrameGroup*> out;
    for (const FrameGroup& g : info.groups)
      if (g.first_frame + g.frames > first && g.first_frame <= last && first <= last) out.push_back(&g);
    return out;
  }

  /// Makes `out` the silence of frames [first, last] of `groups` (their sound is written over it)
  /// and returns the track sample it starts at.
  std::uint64_t begin_sound(const std::vector<const FrameGroup*>& groups, std::size_t first, std::size_t last,
                            Sound& out) const {
    const FrameGroup& a = *groups.front();
    const FrameGroup& b = *groups.back();
    const std::uint64_t start = group_sample(a) + clip(a, group_samples(a), first, last).first;
    const std::uint64_t end = group_sample(b) + clip(b, group_samples(b), first, last).second;
    const auto channels = static_cast<std::uint64_t>(std::max(1, info.sound.channels));
    if (end < start || end - start > kMaxSoundSamples / channels)
      throw DecodeError(
          fmt::format("{}: the sound of frames {}-{} is too long to decode at once", info.name, first, last));
    out.rate = kSoundRate;
    out.channels = info.sound.channels;
    out.samples.assign(static_cast<std::size_t>((end - start) * channels), 0.0f);
    return start;
  }

  /// One group's geometry (a stream and its segment) and, with pictures, its texture block.
  struct Group {
    std::optional<StreamReader> owned;  // a package group's own stream
    const StreamReader* reader = nullptr;
    std::size_t segment = 0;
    std::optional<SegmentTexture> texture;
  };

  Group load(std::size_t g) {
    Group out;
    const bool pictures = o.pictures && info.texture;
    if (stream) {
      out.reader = &*stream;
      out.segment = g;
      if (pictures) out.texture = stream->segment_texture(g);
      return out;
    }
    PackageGroup files = package->fetch_group(o.rendition, g, pictures);
    out.owned.emplace(std::move(files.geometry));
    out.reader = &*out.owned;
    out.texture = std::move(files.texture);
    return out;
  }

  /// Decodes group `g`'s frames in [first, last] into `writer` (its pictures in step).
  void read_group(const FrameGroup& g, std::size_t first, std::size_t last, FrameWriter& writer,
                  SourceRead& result, const std::function<void(std::size_t, std::size_t)>& on_frame) {
    auto t = Clock::now();
    Group group = load(g.index);
    std::unique_ptr<VideoGroupDecoder> video;
    if (group.texture) {
      const auto codec = video_codec_from_id(group.texture->codec);
      if (!codec) throw DecodeError(fmt::format("{}: group {}: unknown texture codec", info.name, g.index));
      video = std::make_unique<VideoGroupDecoder>(*codec, group.texture->width, group.texture->height);
    }
    // The group's stream counts its frames from its own first (a package's) or the stream's.
    const std::size_t base = group.owned ? g.first_frame : 0;
    bool begun = false;
    std::size_t pictures = 0;
    Image picture;
    group.reader->decode_segment(
        group.segment,
        [&](std::size_t local, const Mesh& decoded) {
          const std::size_t frame = base + local;
          result.decode_seconds += seconds_since(t);
          ++result.decoded;
          if (video) {  // pictures before the range's first are decoded, not handed over
            const auto t0 = Clock::now();
            for (; pictures <= frame - g.first_frame; ++pictures) {
              const auto& p = group.texture->packets[pictures];
              picture = video->decode(p.data(), p.size());
            }
            result.texture_seconds += seconds_since(t0);
          }
          if ((frame - first) % o.every == 0) {
            const auto t0 = Clock::now();
            if (!begun) writer.begin_group(g);
            begun = true;
            Mesh refined;
            if (o.subdivide > 0) refined = subdivide_butterfly(decoded, o.subdivide);
            writer.frame(frame, o.subdivide > 0 ? refined : decoded, video ? &picture : nullptr);
            ++result.written;
            result.write_seconds += seconds_since(t0);
            if (on_frame) on_frame(frame, result.written);
          }
          t = Clock::now();
        },
        first > base ? first - base : 0, last - base);
  }
};

FrameSource::FrameSource() : impl_(std::make_unique<Impl>()) {}
FrameSource::~FrameSource() = default;
FrameSource::FrameSource(FrameSource&&) noexcept = default;
FrameSource& FrameSource::operator=(FrameSource&&) noexcept = default;

FrameSource FrameSource::open(const std::string& input, const SourceOptions& options) {
  FrameSource s;
  s.impl_->o = options;
  s.impl_->o.every = std::max<std::size_t>(1, options.every);
  s.impl_->info.name = input;
  if (is_package(input))
    s.impl_->open_package(input);
  else
    s.impl_->open_stream(input);
  return s;
}

const SourceInfo& FrameSource::info() const { return impl_->info; }

void FrameSource::set_rendition(std::size_t rendition) {
  if (!impl_->package) {
    if (rendition != 0)
      throw Error(fmt::format("--rendition {}: {} is a stream (one rendition)", rendition, impl_->info.name));
    return;
  }
  impl_->choose(rendition);
}
const StreamReader* FrameSource::stream() const { return impl_->stream ? &*impl_->stream : nullptr; }
const PackageManifest* FrameSource::manifest() const {
  return impl_->package ? &impl_->package->manifest() : nullptr;
}

std::uint64_t FrameSource::bytes_read() const {
  if (impl_->package) return impl_->package->bytes_fetched();
  std::error_code ec;
  const auto size = std::filesystem::file_size(impl_->info.name, ec);
  return ec ? 0 : size;
}

std::vector<KeyTexture> FrameSource::key_textures(std::size_t first, std::size_t last) const {
  std::vector<KeyTexture> out;
  const StreamReader* reader = stream();
  if (!reader || reader->info().has_texture()) return out;
  for (std::size_t i = 0; i < reader->segments().size(); ++i) {
    const SegmentInfo& seg = reader->segments()[i];
    if (std::size_t{seg.first_frame} + seg.frames <= first || seg.first_frame > last) continue;
    std::string reference;
    try {
      reference = reader->key_texture(i);
    } catch (const DecodeError&) {
      continue;  // a damaged segment: reading it says so (or skips it)
    }
    if (reference.empty()) continue;
    const std::string path = reader->resolve_texture(reference);  // what the decoded frames name
    if (std::any_of(out.begin(), out.end(), [&](const KeyTexture& k) { return k.path == path; })) continue;
    std::error_code ec;
    out.push_back({reference, path, std::filesystem::is_regular_file(path, ec), seg.first_frame, seg.frames});
  }
  return out;
}

SourceRead FrameSource::read(std::size_t first, std::size_t last, FrameWriter& writer,
                             const std::function<void(std::size_t, std::size_t)>& on_frame,
                             const std::function<void(const DamagedGroup&)>& on_damage) {
  Impl& s = *impl_;
  SourceRead result;
  last = std::min(last, s.info.frames == 0 ? 0 : s.info.frames - 1);
  const std::vector<const FrameGroup*> groups = s.groups_of(first, last);
  // The range's sound: silence to begin with, each group's part written over it.
  const bool sound = s.o.sound && s.info.sound.codec != 0 && !groups.empty();
  const std::uint64_t sound_start = sound ? s.begin_sound(groups, first, last, result.sound) : 0;
  for (const FrameGroup* group : groups) {
    const FrameGroup& g = *group;
    try {
      s.read_group(g, first, last, writer, result, on_frame);
    } catch (const DecodeError& e) {
      if (!s.o.skip_damaged) throw;
      result.damaged.push_back({g.first_frame, g.frames, e.what()});
      if (on_damage) on_damage(result.damaged.back());
      continue;  // its sound is left out with its frames
    }
    if (!sound) continue;
    try {
      s.read_sound(g, first, last, sound_start, result.sound);
    } catch (const Error& e) {  // damaged, or (a package's) missing
      if (!s.o.skip_damaged || !damaged_or_missing(e)) throw;
      result.sound_damaged.push_back({g.first_frame, g.frames, e.what()});
      if (on_damage) on_damage(result.sound_damaged.back());
    }
  }
  writer.finish();
  return result;
}

SourceSound FrameSource::sound(std::size_t first, std::size_t last,
                               const std::function<void(const DamagedGroup&)>& on_damage) {
  Impl& s = *impl_;
  SourceSound out;
  if (s.info.sound.codec == 0) return out;
  last = std::min(last, s.info.frames == 0 ? 0 : s.info.frames - 1);
  const std::vector<const FrameGroup*> groups = s.groups_of(first, last);
  if (groups.empty()) return out;
  const std::uint64_t start = s.begin_sound(groups, first, last, out.sound);
  for (const FrameGroup* g : groups) {
    try {
      s.read_sound(*g, first, last, start, out.sound);
    } catch (const Error& e) {  // damaged, or (a package's) missing
      if (!s.o.skip_damaged || !damaged_or_missing(e)) throw;
      out.damaged.push_back({g->first_frame, g->frames, e.what()});
      if (on_damage) on_damage(out.damaged.back());
    }
  }
  return out;
}

std::vector<const FrameGroup*> FrameSource::groups(std::size_t first, std::size_t last) const {
  return impl_->groups_of(first, last);
}

SegmentTexture FrameSource::texture_block(std::size_t group) {
  Impl& s = *impl_;
  if (!s.info.texture) throw Error(fmt::format("{}: no texture track", s.info.name));
  if (group >= s.info.groups.size()) throw Error(fmt::format("{}: no group {}", s.info.name, group));
  if (s.stream) return s.stream->segment_texture(group);
  PackageGroup files = s.package->fetch_group(s.o.rendition, group, true);
  if (!files.texture) throw DecodeError(fmt::format("{}: group {} has no texture block", s.info.name, group));
  return std::move(*files.texture);
}

namespace {

/// The one frame asked for.
class OneFrame : public FrameWriter {
 public:
  explicit OneFrame(DecodedFrame& out) : out_(out) {}
  void frame(std::size_t, const Mesh& mesh, const Image* picture) override {
    out_.mesh = mesh;
    if (picture) out_.picture = *picture;
  }

 private:
  DecodedFrame& out_;
};

}  // namespace

DecodedFrame FrameSource::frame_at(std::size_t frame) {
  DecodedFrame out;
  OneFrame writer(out);
  if (read(frame, frame, writer).written != 1)
    throw DecodeError(fmt::format("{}: frame {} could not be decoded", impl_->info.name, frame));
  return out;
}

namespace {

/// Decoded frames into an evaluation.
class EvaluatingWriter : public FrameWriter {
 public:
  explicit EvaluatingWriter(SequenceEvaluator& evaluator, std::string source)
      : evaluator_(evaluator), source_(std::move(source)) {}
  void frame(std::size_t frame, const Mesh& mesh, const Image* picture) override {
    evaluator_.add(mesh, fmt::format("{} frame {}", source_, frame), picture);
  }

 private:
  SequenceEvaluator& evaluator_;
  std::string source_;
};

}  // namespace

SequenceEvaluation evaluate_source(const Sequence& reference, FrameSource& test, std::size_t first,
                                   const Sequence* ground_truth, const CompareOptions& options,
                                   const FrameEvaluationSink& on_frame) {
  if (ground_truth && ground_truth->size() != reference.size())
    throw Error(fmt::format("{} has {} frames but {} has {}", ground_truth->source(), ground_truth->size(),
                            reference.source(), reference.size()));
  SequenceEvaluator evaluator(reference, ground_truth, options, on_frame);
  EvaluatingWriter writer(evaluator, test.info().name);
  const std::size_t last = first + reference.size() - 1;
  const SourceRead read = test.read(first, last, writer);
  if (!read.damaged.empty()) throw DecodeError(read.damaged.front().error);
  return evaluator.finish();
}

}  // namespace tempomesh
