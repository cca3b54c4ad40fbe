#include "tempomesh/package/package_concat.h"

#include "tempomesh/codec/concat.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/sha256.h"

#include <fmt/format.h>

#include <limits>

namespace tempomesh {
namespace {

/// One input: its manifest and the folder its URLs are relative to.
struct Input {
  std::string name;
  std::filesystem::path folder;
  PackageManifest manifest;
};

Input open_input(const std::filesystem::path& path) {
  Input in;
  const std::filesystem::path manifest = manifest_path(path);
  in.name = manifest.string();
  in.folder = manifest.has_parent_path() ? manifest.parent_path() : std::filesystem::path(".");
  in.manifest = read_manifest(manifest);
  return in;
}

/// The N of a version "1.N" (parse_manifest has checked the "1."); a number too long for
/// an int is taken as newer than any.
int minor_version(const std::string& version) {
  const std::string minor = version.substr(2);
  if (minor.empty() || minor.size() > 6 || minor.find_first_not_of("0123456789") != std::string::npos)
    return std::numeric_limits<int>::max();
  return std::stoi(minor);
}

/// Refuses `in` unless it agrees with `first` on what applies to all frames.
void check_agrees(const Input& in, const Input& first) {
  const PackageManifest& a = first.manifest;
  const PackageManifest& b = in.manifest;
  const auto differ = [&](const std::string& what, const std::string& x, const std::string& y) {
    throw Error(fmt::format("{}: {} {}, but {} has {} (packages of one input and one ladder agree)", in.name,
                            what, y, first.name, x));
  };
  if (b.fps != a.fps) differ("fps", fmt::format("{}", a.fps), fmt::format("{}", b.fps));
  if (b.units != a.units) differ("units", "'" + a.units + "'", "'" + b.units + "'");
  const auto sound = [](const PackageManifest& m) {
    return m.sound ? fmt::format("opus, {} channels", m.sound->channels) : std::string("none");
  };
  if (sound(b) != sound(a)) differ("sound track", sound(a), sound(b));
  if (b.renditions.size() != a.renditions.size())
    differ("renditions:", std::to_string(a.renditions.size()), std::to_string(b.renditions.size()));
  for (std::size_t k = 0; k < a.renditions.size(); ++k) {
    const PackageManifest::Rendition& x = a.renditions[k];
    const PackageManifest::Rendition& y = b.renditions[k];
    const std::string r = fmt::format("rendition {}:", k);
    if (y.id != x.id) differ(r + " id", x.id, y.id);
    if (y.tolerance != x.tolerance)
      differ(r + " tolerance", fmt::format("{}", x.tolerance), fmt::format("{}", y.tolerance));
    if (y.ladder_step != x.ladder_step)
      differ(r + " ladder step", "'" + x.ladder_step + "'", "'" + y.ladder_step + "'");
    const auto track = [](const PackageManifest::Rendition& t) {
      return t.texture ? fmt::format("{} {}x{} ({})", t.texture_codec, t.texture_width, t.texture_height,
                                     t.webcodecs_codec)
                       : std::string("none");
    };
    if (track(y) != track(x)) differ(r + " texture track", track(x), track(y));
  }
}

/// The sound files of `in`, its groups from `first_group` on in the join: read, checked (size,
/// SHA-256, a first sample that runs on), renumbered to run on from `samples` (which they
/// advance), added to `joined`'s sound and to `files` (the bytes to write).
void join_sound(const Input& in, std::size_t first_group, PackageManifest& joined, std::uint64_t& samples,
                std::vector<std::pair<PackageFile, std::string>>& files) {
  const PackageManifest& m = in.manifest;
  const std::uint64_t part_start = samples;  // where this package's sound goes
  for (std::size_t g = 0; g < m.groups.size(); ++g) {
    const PackageFile& f = m.sound->files[g];
    const std::string what = fmt::format("{}: group {}'s sound", in.name, g);
    std::string bytes;
    try {
      bytes = read_regular_file(in.folder / f.url, f.bytes);
    } catch (const IoError& e) {
      throw DecodeError(fmt::format("{}: {}", what, e.what()));
    }
    check_package_file(bytes, f, what);
    const SegmentSound sound =
        parse_sound_block(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), what);
    if (sound.first_sample != samples - part_start)
      throw DecodeError(fmt::format("{}: starts at sample {}, not {} (its package's sound has a gap)", what,
                                    sound.first_sample, samples - part_start));
    const std::size_t group = first_group + g;
    const std::vector<std::uint8_t> renumbered =
        renumber_sound_block({bytes.begin(), bytes.end()}, static_cast<std::uint32_t>(group),
                             static_cast<std::uint32_t>(joined.groups[group].first_frame), samples);
    samples += sound.samples;
    PackageFile moved{sound_file_url(group), renumbered.size(),
                      sha256_hex(renumbered.data(), renumbered.size())};
    joined.sound->files.push_back(moved);
    files.emplace_back(moved, std::string(renumbered.begin(), renumbered.end()));
  }
}

}  // namespace

PackageConcatResult concat_packages(const std::vector<std::filesystem::path>& inputs,
                                    const std::filesystem::path& output,
                                    const PackageConcatOptions& options) {
  if (inputs.empty()) throw Error("concat: no input packages");
  std::vector<Input> in;
  in.reserve(inputs.size());
  for (const std::filesystem::path& path : inputs) {
    in.push_back(open_input(path));
    if (same_file(in.back().folder, output))
      throw Error(fmt::format("{}: the output folder is the folder of the input {} (it would be lost)",
                              output.string(), in.back().name));
  }
  PackageConcatResult result;
  std::vector<ChunkInfo> chunks;
  std::vector<std::uint32_t> frames;
  std::vector<std::string> names;
  std::uint64_t total_frames = 0, total_groups = 0, total_files = 0;
  for (const Input& p : in) {
    const PackageManifest& m = p.manifest;
    if (!m.chunk)
      throw Error(p.name +
                  ": no chunk record (only packages of part of an input, made with --frames or --chunks, "
                  "can be joined; a package made before manifest version 1.1 has none: package it again)");
    if (minor_version(m.version) > minor_version(kManifestVersion))
      throw Error(
          fmt::format("{}: manifest version {}, newer than this tempomesh writes ({}): its fields "
                      "would be lost in the join",
                      p.name, m.version, kManifestVersion));
    check_agrees(p, in.front());
    if (total_frames + m.frames > kMaxPackageFrames || total_groups + m.groups.size() > kMaxPackageGroups)
      throw Error(fmt::format("{}: the joined package would have more than {} frames or {} groups", p.name,
                              kMaxPackageFrames, kMaxPackageGroups));
    PackageConcatPart part;
    part.name = p.name;
    part.first_frame = total_frames;
    part.frames = m.frames;
    part.groups = m.groups.size();
    part.chunk = *m.chunk;
    result.parts.push_back(part);
    chunks.push_back(*m.chunk);
    frames.push_back(static_cast<std::uint32_t>(m.frames));
    names.push_back(p.name);
    total_frames += m.frames;
    total_groups += m.groups.size();
    for (const PackageManifest::Rendition& r : m.renditions)
      total_files += r.geometry.size() + r.texture_files.size();
  }
  check_chunks_tile(chunks, frames, names);

  // The joined manifest: the first input's, its groups and files those of all, renumbered.
  PackageManifest& joined = result.manifest;
  joined = in.front().manifest;
  joined.version = kManifestVersion;
  joined.generator = "tempomesh concat";
  joined.frames = total_frames;
  joined.groups.clear();
  for (PackageManifest::Rendition& r : joined.renditions) {
    r.geometry.clear();
    r.texture_files.clear();
    r.group_key_vertices.clear();
  }
  if (joined.sound) joined.sound->files.clear();
  // The sound files are renumbered (their group, first frame and first sample run on), so
  // read here, checked, and written from memory.
  std::vector<std::pair<PackageFile, std::string>> sounds;
  std::uint64_t sound_samples = 0;
  // Every file's place in the join: (input, its file, the joined file).
  struct Copy {
    std::size_t part;
    PackageFile from, to;
    std::string what;
  };
  std::vector<Copy> copies;
  copies.reserve(total_files);
  for (std::size_t p = 0; p < in.size(); ++p) {
    const PackageManifest& m = in[p].manifest;
    joined.bbox_min = joined.bbox_min.cwiseMin(m.bbox_min);
    joined.bbox_max = joined.bbox_max.cwiseMax(m.bbox_max);
    const std::size_t first_group = joined.groups.size();
    for (PackageManifest::Group g : m.groups) {
      g.first_frame += result.parts[p].first_frame;
      joined.groups.push_back(g);
    }
    for (std::size_t k = 0; k < m.renditions.size(); ++k) {
      const PackageManifest::Rendition& from = m.renditions[k];
      PackageManifest::Rendition& to = joined.renditions[k];
      const auto place = [&](const PackageFile& f, std::size_t g, GroupFile kind) {
        PackageFile moved = f;
        moved.url = group_file_url(to.id, first_group + g, kind);
        copies.push_back({p, f, moved, fmt::format("{}: rendition {}, group {}", in[p].name, from.id, g)});
        return moved;
      };
      for (std::size_t g = 0; g < m.groups.size(); ++g) {
        to.geometry.push_back(place(from.geometry[g], g, GroupFile::geometry));
        if (to.texture) to.texture_files.push_back(place(from.texture_files[g], g, GroupFile::texture));
        to.group_key_vertices.push_back(from.group_key_vertices[g]);
      }
    }
    if (m.sound) join_sound(in[p], first_group, joined, sound_samples, sounds);
  }
  joined.chunk = chunks.front();
  update_rates(joined);
  // The joined manifest must be one a reader reads (within its size, its rates within the
  // limits): known before a byte is copied.
  const std::string manifest = write_manifest(joined);
  try {
    (void)parse_manifest(manifest, "the joined manifest");
  } catch (const DecodeError& e) {
    throw Error(fmt::format("{}: the join would not be a readable package ({})", output.string(), e.what()));
  }

  OutputSet out;
  out.make_folder(output);
  for (const PackageManifest::Rendition& r : joined.renditions) out.make_folder(output / r.id);
  if (joined.sound) out.make_folder(output / "audio");
  for (const auto& [file, bytes] : sounds) {
    out.write(output / file.url, bytes);
    result.bytes += bytes.size();
  }
  for (std::size_t i = 0; i < copies.size(); ++i) {
    const Copy& c = copies[i];
    std::string bytes;
    try {
      bytes = read_regular_file(in[c.part].folder / c.from.url, c.from.bytes);
    } catch (const IoError& e) {
      throw DecodeError(fmt::format("{}: {}", c.what, e.what()));
    }
    check_package_file(bytes, c.from, c.what);
    out.write(output / c.to.url, bytes);
    result.bytes += bytes.size();
    if (options.on_file) options.on_file(i + 1, copies.size());
  }
  out.write(output / kManifestName, manifest);
  result.bytes += manifest.size();
  result.files = out.commit();
  return result;
}

}  // namespace tempomesh
