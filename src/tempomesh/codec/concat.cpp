#include "tempomesh/codec/concat.h"

#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/codec/detail/container.h"
#include "tempomesh/core/files.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>

namespace tempomesh {

using namespace codec;

namespace {

/// "input frames 100-199" (every step-th from first).
std::string input_frames_text(const ChunkInfo& c, std::uint32_t frames) {
  std::string text = frames == 1 ? fmt::format("input frame {}", c.first)
                                 : fmt::format("input frames {}-{}", c.first, c.last_input_frame(frames));
  if (c.step > 1) text += fmt::format(" every {}", c.step);
  return text;
}

}  // namespace

void check_chunks_tile(const std::vector<ChunkInfo>& chunks, const std::vector<std::uint32_t>& frames,
                       const std::vector<std::string>& names) {
  for (std::size_t i = 1; i < chunks.size(); ++i) {
    const ChunkInfo& a = chunks[i - 1];
    const ChunkInfo& b = chunks[i];
    if (b.step != a.step)
      throw Error(fmt::format("{}: a chunk of every {} input frames after {} of every {}", names[i], b.step,
                              names[i - 1], a.step));
    if (b.input_frames != a.input_frames)
      throw Error(
          fmt::format("{}: a chunk of a {}-frame input after {} of a {}-frame one (not the same input)",
                      names[i], b.input_frames, names[i - 1], a.input_frames));
    const std::uint64_t next = std::uint64_t{a.first} + std::uint64_t{a.step} * frames[i - 1];
    if (b.first != next) {
      const char* what = b.first > next ? "leaves a gap after" : "overlaps or comes before";
      throw Error(fmt::format("{} ({}) {} {} ({}): the next chunk must start at input frame {}", names[i],
                              input_frames_text(b, frames[i]), what, names[i - 1],
                              input_frames_text(a, frames[i - 1]), next));
    }
  }
}

namespace {

/// Refuses a chunk whose header says of its frames what the first one's does not.
void check_agrees(const StreamReader& r, const StreamReader& front) {
  const StreamInfo& info = r.info();
  const StreamInfo& first = front.info();
  const auto differ = [&](const std::string& what, const std::string& a, const std::string& b) {
    throw Error(fmt::format("{}: {} {}, but {} has {} (chunks of one encode agree)", r.name(), what, b,
                            front.name(), a));
  };
  if (info.version_minor != first.version_minor)
    differ("format version", fmt::format("1.{}", first.version_minor),
           fmt::format("1.{}", info.version_minor));
  if (info.has_uvs != first.has_uvs)
    differ("UVs:", first.has_uvs ? "yes" : "no", info.has_uvs ? "yes" : "no");
  if (info.texture.codec != first.texture.codec || info.texture.width != first.texture.width ||
      info.texture.height != first.texture.height) {
    const auto track = [](const TextureTrackInfo& t) {
      return t.codec == 0 ? std::string("none")
                          : fmt::format("{} {}x{}", texture_codec_name(t.codec), t.width, t.height);
    };
    differ("texture track", track(first.texture), track(info.texture));
  }
  if (info.sound.codec != first.sound.codec || info.sound.channels != first.sound.channels) {
    const auto track = [](const SoundTrackInfo& t) {
      return t.codec == 0 ? std::string("none") : fmt::format("opus, {} channels", t.channels);
    };
    differ("sound track", track(first.sound), track(info.sound));
  }
  if (info.fps != first.fps) differ("fps", fmt::format("{}", first.fps), fmt::format("{}", info.fps));
  if (info.tolerance != first.tolerance)
    differ("tolerance", fmt::format("{}", first.tolerance), fmt::format("{}", info.tolerance));
  if (info.units != first.units) differ("units", "'" + first.units + "'", "'" + info.units + "'");
}

/// Opens the chunks and checks that they can be joined: whole, with chunk records, agreeing,
/// tiling their input; `result.parts` says where each goes.
std::vector<StreamReader> open_chunks(const std::vector<std::filesystem::path>& inputs,
                                      ConcatResult& result) {
  std::vector<StreamReader> readers;
  readers.reserve(inputs.size());
  std::vector<ChunkInfo> chunks;
  std::vector<std::uint32_t> frames;
  std::vector<std::string> names;
  std::uint64_t total_frames = 0, total_segments = 0;
  for (const std::filesystem::path& in : inputs) {
    readers.push_back(StreamReader::open(in));
    const StreamReader& r = readers.back();
    const StreamInfo& info = r.info();
    if (!info.indexed)
      throw DecodeError(r.name() + ": its index is missing or damaged (an unfinished or damaged stream)");
    if (!info.chunk)
      throw Error(r.name() +
                  ": no chunk record (only streams encoded from part of an input, with --frames, can be "
                  "joined)");
    // A texture track of unknown size: no segment's texture block could be read; say why.
    if (info.has_texture() && info.texture.width == 0) (void)r.segment_texture(0);
    check_agrees(r, readers.front());
    if (total_frames + info.frames > std::numeric_limits<std::uint32_t>::max() ||
        total_segments + r.segments().size() > std::numeric_limits<std::uint32_t>::max())
      throw Error(r.name() + ": the joined stream would have more than 2^32 frames or segments");
    result.parts.push_back({r.name(), static_cast<std::uint32_t>(total_frames), info.frames,
                            static_cast<std::uint32_t>(r.segments().size()), *info.chunk});
    chunks.push_back(*info.chunk);
    frames.push_back(info.frames);
    names.push_back(r.name());
    total_frames += info.frames;
    total_segments += r.segments().size();
  }
  check_chunks_tile(chunks, frames, names);
  return readers;
}

/// Without a texture track, key frames name texture files relative to their stream's folder; the
/// payloads are copied as they are, so they must resolve the same from the output's.
void check_texture_references(const std::vector<StreamReader>& readers,
                              const std::vector<std::filesystem::path>& inputs,
                              const std::filesystem::path& output) {
  const std::filesystem::path out_folder =
      std::filesystem::weakly_canonical(std::filesystem::absolute(output).parent_path());
  for (std::size_t p = 0; p < readers.size(); ++p) {
    const StreamReader& r = readers[p];
    if (r.info().has_texture() ||
        std::filesystem::weakly_canonical(std::filesystem::absolute(inputs[p]).parent_path()) == out_folder)
      continue;
    for (std::size_t i = 0; i < r.segments().size(); ++i) {
      const std::string reference = r.key_texture(i);
      if (!reference.empty() && std::filesystem::path(reference).is_relative())
        throw Error(
            fmt::format("{}: its key frames name their texture ({}) relative to its folder, which the "
                        "joined stream would not find from {}; write it beside the chunks, or encode "
                        "with a texture track",
                        r.name(), reference, out_folder.string()));
    }
  }
}

}  // namespace

ConcatResult concat_streams(const std::vector<std::filesystem::path>& inputs,
                            const std::filesystem::path& output, const ConcatOptions& options) {
  if (inputs.empty()) throw Error("concat: no input streams");
  for (const std::filesystem::path& in : inputs)
    if (same_file(in, output))
      throw Error(fmt::format("{}: the output is one of the inputs (it would be lost)", output.string()));
  ConcatResult result;
  const std::vector<StreamReader> readers = open_chunks(inputs, result);
  check_texture_references(readers, inputs, output);
  StreamInfo info = readers.front().info();
  info.frames = result.parts.back().first_frame + result.parts.back().frames;
  info.segments = 0;
  info.chunk = result.parts.front().chunk;
  info.texture.bytes = 0;
  info.sound.samples = info.sound.bytes = 0;
  for (const StreamReader& r : readers) {
    info.segments += static_cast<std::uint32_t>(r.segments().size());
    info.bbox_min = info.bbox_min.cwiseMin(r.info().bbox_min);
    info.bbox_max = info.bbox_max.cwiseMax(r.info().bbox_max);
    info.texture.bytes += r.info().texture.bytes;
  }

  StagedFile staged(output);
  std::ofstream out(staged.temp(), std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(output.string() + ": cannot create the file");
  std::uint64_t offset = 0;
  const auto write = [&](const std::vector<std::uint8_t>& bytes) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw IoError(output.string() + ": write failed: " + std::strerror(errno));
    offset += bytes.size();
  };
  StreamInfo provisional = info;  // as the writer's: no index, no counts (a reader of a cut-off file scans)
  provisional.frames = provisional.segments = 0;
  write(header_bytes(provisional, 0, 0));
  std::vector<SegmentInfo> index;
  std::uint64_t sound_samples = 0;  // of the joined stream's sound so far
  for (std::size_t p = 0; p < readers.size(); ++p) {
    const StreamReader& r = readers[p];
    const std::uint64_t sound_start = sound_samples;  // where this chunk's sound goes
    for (std::size_t i = 0; i < r.segments().size(); ++i) {
      std::vector<std::uint8_t> bytes = r.segment_bytes(i);  // both checksums checked
      SegmentHeader h;
      if (!parse_segment_header(bytes.data(), h))
        throw DecodeError(r.name() + ": segment " + std::to_string(i) + ": segment header damaged");
      h.index = static_cast<std::uint32_t>(index.size());
      h.first_frame += result.parts[p].first_frame;
      const std::vector<std::uint8_t> header = segment_header_bytes(h);
      std::copy(header.begin(), header.end(), bytes.begin());
      SegmentInfo s = r.segments()[i];
      s.offset = offset;
      s.bytes = static_cast<std::uint32_t>(bytes.size());
      s.first_frame = h.first_frame;
      write(bytes);
      if (info.has_sound()) {
        // 1.3: the segment's sound block, copied likewise; its first sample runs on from the
        // chunks before, so the joined sound has no gap (each chunk holds its frames' span).
        std::vector<std::uint8_t> sound = r.sound_block(i);  // both checksums checked
        SoundBlockHeader sh;
        parse_sound_block_header(sound.data(), sh);
        if (sh.first_sample != sound_samples - sound_start)
          throw DecodeError(fmt::format("{}: segment {}'s sound starts at sample {}, not {}", r.name(), i,
                                        sh.first_sample, sound_samples - sound_start));
        const std::vector<std::uint8_t> rewritten =
            renumber_sound_block(std::move(sound), h.index, h.first_frame, sound_samples);
        sound_samples += sh.samples;
        s.sound_bytes = static_cast<std::uint32_t>(rewritten.size());
        s.sound_first_sample = sound_samples - sh.samples;
        info.sound.samples += sh.samples;
        info.sound.bytes += rewritten.size();
        write(rewritten);
      }
      index.push_back(s);
      if (options.on_segment) options.on_segment(index.size(), info.segments);
    }
  }
  write(chunk_record_bytes(*info.chunk));
  const std::uint64_t index_offset = offset;
  const std::vector<std::uint8_t> index_data = index_bytes(index, info.has_texture());
  write(index_data);
  out.seekp(0);
  const std::vector<std::uint8_t> header =
      header_bytes(info, index_offset, static_cast<std::uint32_t>(index_data.size()));
  out.write(reinterpret_cast<const char*>(header.data()), static_cast<std::streamsize>(header.size()));
  out.close();
  if (!out) throw IoError(output.string() + ": write failed: " + std::strerror(errno));
  staged.commit();
  result.info = info;
  result.info.version_major = kTmvVersionMajor;
  result.info.version_minor = info.has_sound() ? 3 : 2;
  result.bytes = offset;
  return result;
}

}  // namespace tempomesh
