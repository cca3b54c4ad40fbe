// tempomesh decode: a stream or a package back to mesh files (or glTF), through the one
// source of decoded frames (pipeline/source.h) into one of io's frame writers.
#include "commands.h"

#include "tempomesh/audio/sound.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/core/subdivide.h"
#include "tempomesh/io/frame_writer.h"
#include "tempomesh/io/glb_writer.h"
#include "tempomesh/pipeline/report.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/pipeline/webm_export.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

namespace tempomesh::cli {
namespace {

GlbWriterOptions glb_options(const DecodeArgs& args, const SourceInfo& in) {
  GlbWriterOptions o;
  (args.export_file ? o.file : o.folder) = args.output;
  if (args.glb.layout != "auto") o.layout = args.glb.layout == "morph" ? GlbLayout::morph : GlbLayout::frames;
  o.texture_track = in.texture && !args.no_textures;
  o.pictures = !args.no_textures;
  o.jpeg_quality = args.glb.jpeg_quality;
  o.fps = in.fps / static_cast<double>(args.every);
  o.units = args.glb.units;
  o.quantize = !args.glb.no_quantize;
  o.position_bits = args.glb.position_bits;
  o.meshopt = args.glb.meshopt;
  o.texture_folder = in.package ? in.folder : std::filesystem::path();
  o.remote = in.remote;
  o.input = args.input;
  return o;
}

}  // namespace

void run_decode(DecodeArgs& args) {
  const bool glb = args.format == "glb";
  if (!glb && args.format != "obj" && args.format != "ply")
    throw UsageError(fmt::format("--format {}: expected obj, ply or glb", args.format));
  const FrameFormat format = glb ? FrameFormat::obj : parse_format_option(args.format);
  if (glb && args.glb.meshopt && !glb_meshopt_available())
    throw UsageError("--meshopt: this build has no meshoptimizer (Debian's libmeshoptimizer-dev)");
  if (args.export_file && std::filesystem::path(args.output).extension() != ".glb")
    throw UsageError(fmt::format("-o {}: export writes a .glb file", args.output));
  const FrameRange range = frame_range_option(args.frames);  // before the input is read
  SourceOptions so;
  so.rendition = args.rendition;
  so.pictures = !args.no_textures && (glb || format == FrameFormat::obj);
  so.skip_damaged = args.skip_damaged;
  so.every = args.every;
  so.subdivide = args.subdivide;
  so.sound = !args.no_audio;
  FrameSource source = FrameSource::open(args.input, so);
  const SourceInfo& in = source.info();
  if (range.first >= in.frames)
    throw Error(fmt::format("{}: no frame in the range {}", args.input, args.frames));
  const std::size_t first = range.first, last = std::min<std::size_t>(range.last, in.frames - 1);
  const bool pictures = in.texture && so.pictures;
  const std::filesystem::path folder(args.output);
  // Every output planned (and checked) before any work.
  std::vector<std::filesystem::path> planned;
  std::size_t wanted = 0;
  for (std::size_t f = first; f <= last; f += args.every, ++wanted)
    for (auto& p : mesh_frame_files(folder, f, format, pictures)) planned.push_back(std::move(p));
  if (glb)
    planned = args.export_file ? std::vector<std::filesystem::path>{folder}
                               : glb_group_files(folder, in.groups, first, last, args.every);
  // A stream without a texture track: the key frames' texture files, copied beside the frames.
  std::vector<std::string> warnings;
  std::vector<std::filesystem::path> textures;
  std::size_t missing = 0;
  for (const KeyTexture& k :
       args.no_textures || glb ? std::vector<KeyTexture>{} : source.key_textures(first, last)) {
    if (k.found) {
      textures.push_back(k.path);
      continue;
    }
    ++missing;
    warnings.push_back(
        fmt::format("{}: the texture {} (named by the key frame of frames {}-{}) is not there (copy it "
                    "beside the stream); the MTLs name it anyway",
                    args.input, k.path.string(), k.first_frame, k.first_frame + k.frames - 1));
  }
  const auto copies = texture_copies(textures, folder);
  for (const auto& [from, to] : copies) planned.push_back(to);
  // The sound track, beside the frames (glTF has no ratified audio extension).
  const bool audio = so.sound && in.sound.codec != 0;
  const std::filesystem::path audio_file =
      args.export_file ? std::filesystem::path(folder).replace_extension(".wav") : folder / kDecodedSoundName;
  if (audio) planned.push_back(audio_file);
  if (!args.webm.empty()) {
    if (std::filesystem::path(args.webm).extension() != ".webm")
      throw UsageError(fmt::format("--webm {}: a .webm file", args.webm));
    if (!in.texture && in.sound.codec == 0)
      throw Error(fmt::format("{}: no texture track and no sound track for --webm", args.input));
    planned.push_back(args.webm);
  }
  check_outputs(
      planned,
      {{},
       in.package ? std::vector<std::filesystem::path>{} : std::vector{std::filesystem::path(args.input)}},
      args.overwrite);
  // Every file is staged beside its destination and moved into place only when the whole
  // decode succeeded.
  OutputSet outputs;
  std::unique_ptr<FrameWriter> writer;
  GlbFramesWriter* glb_writer = nullptr;
  if (glb) {
    auto w = std::make_unique<GlbFramesWriter>(glb_options(args, in), outputs, warnings);
    glb_writer = w.get();
    writer = std::move(w);
  } else {
    writer = std::make_unique<MeshFramesWriter>(MeshFramesOptions{folder, format, pictures, copies}, outputs);
  }
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("decode", wanted);
  const SourceRead read = source.read(
      first, last, *writer,
      [&](std::size_t frame, std::size_t n) {
        if (!glb)
          note(fmt::format("decode: frame {} -> {}", frame,
                           (folder / frame_file_name(frame, format)).string()));
        bar.update(n);
      },
      [&](const DamagedGroup& d) { warn(fmt::format("skipped: {}", d.error)); });
  bar.finish();
  if (read.decoded == 0 && read.damaged.empty())
    throw Error(fmt::format("{}: no frame in the range {}", args.input, args.frames));
  if (read.decoded == 0)
    throw Error(fmt::format("{}: every segment in the range is damaged; no frame decoded", args.input));
  if (read.written == 0)
    throw Error(
        fmt::format("{}: the frames --every {} keeps are all in damaged segments", args.input, args.every));
  std::optional<WebmExport> webm;
  if (!args.webm.empty()) {
    webm = webm_of(source, first, last);
    outputs.write(args.webm,
                  std::string_view(reinterpret_cast<const char*>(webm->bytes.data()), webm->bytes.size()));
  }
  if (audio) {
    if (!audio_file.parent_path().empty()) outputs.make_folder(audio_file.parent_path());
    const std::vector<std::uint8_t> wav = wav_bytes(read.sound);
    outputs.write(audio_file, std::string_view(reinterpret_cast<const char*>(wav.data()), wav.size()));
  }
  outputs.commit();
  for (const std::string& w : warnings) warn(w);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::vector<GlbFileReport> files = glb_writer ? glb_writer->files() : std::vector<GlbFileReport>{};
  nlohmann::json j = decode_json(source, read, files);
  j.update({{"input", args.input},
            {"output", args.output},
            {"textures", pictures},
            {"texture_files_copied", copies.size()},
            {"texture_files_missing", missing},
            {"sound_file", audio ? nlohmann::json(audio_file.string()) : nlohmann::json(nullptr)},
            {"webm", webm ? nlohmann::json{{"file", args.webm},
                                           {"bytes", webm->bytes.size()},
                                           {"first_frame", webm->first_frame},
                                           {"frames", webm->frames},
                                           {"video", webm->video},
                                           {"sound", webm->sound},
                                           {"sound_kbit_per_s", webm->sound_kbps}}
                          : nlohmann::json(nullptr)},
            {"seconds", seconds}});
  if (args.json) return print_json(j);
  print_text(decode_text(source, read, files, args.output));
}

void add_glb_options(CLI::App* cmd, GlbArgs& glb) {
  cmd->add_option("--glb-layout", glb.layout,
                  "glTF: each group's frames as morph targets of its first (morph), as one mesh per frame "
                  "(frames: the only layout with a texture per frame), or auto (frames with a texture "
                  "track, morph otherwise)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "morph", "frames"}));
  cmd->add_flag("--meshopt", glb.meshopt,
                "glTF: compress vertices and indices with EXT_meshopt_compression (three.js and Babylon.js "
                "read it, Blender does not)");
  cmd->add_option("--position-bits", glb.position_bits,
                  "glTF: bits of the position grid over each group's box (KHR_mesh_quantization; 14 is "
                  "gltfpack's default: a smaller file, 4x the error)")
      ->capture_default_str()
      ->check(CLI::Range(8, 16));
  cmd->add_flag("--no-quantize", glb.no_quantize,
                "glTF: 32-bit float positions and UVs instead of KHR_mesh_quantization's integers");
  cmd->add_option("--jpeg-quality", glb.jpeg_quality, "glTF: JPEG quality of the texture track's pictures")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--units", glb.units,
                  "glTF: the unit of the stream's coordinates (mm, cm, m, in, ft) when the stream names none "
                  "or the wrong one (glTF is in metres)")
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "ft"}));
}

void add_decode_options(CLI::App* cmd, DecodeArgs& args) {
  cmd->add_option("input", args.input,
                  "Stream (.tmv), or a packaged stream: its folder, manifest.json or "
                  "http://HOST:PORT/.../manifest.json")
      ->required();
  cmd->add_option("--rendition", args.rendition, "Of a packaged stream: which rendition (0: the finest)")
      ->capture_default_str();
  cmd->add_option("--frames", args.frames,
                  "Only frames A-B (A-: to the end; A: one frame); decodes only the segments needed");
  cmd->add_option("--every", args.every,
                  "Write only every N-th of those frames, from the first (each is still decoded: a frame "
                  "needs its group's)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option(
         "--subdivide", args.subdivide,
         "Refine each decoded frame by this many levels of butterfly subdivision (4x the faces per level)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxSubdivisionLevels));
  cmd->add_flag("--skip-damaged", args.skip_damaged,
                "Skip damaged segments (reported on stderr) and decode the others; their sound is silence");
  cmd->add_option("--webm", args.webm,
                  "Also write the texture track and the sound as one WebM FILE.webm that ordinary players "
                  "open (the atlas as coded, the sound coded again as one Opus track; the whole groups "
                  "that hold the frames)");
  cmd->add_flag("--no-audio", args.no_audio,
                "Leave the sound track out (otherwise written as 16-bit WAV: OUTDIR/audio.wav, or beside "
                "the .glb of export, the frames' time span at normal speed whatever --every is)");
  cmd->add_flag("--json", args.json, "Print a JSON report on stdout");
  add_overwrite_flags(cmd, args.overwrite);
}

void add_decode(CLI::App& app) {
  auto args = std::make_shared<DecodeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "decode",
      "Decode a .tmv stream or a package into OUTDIR/%05d.obj (or .ply) with UVs, or one OUTDIR/%05d.glb per "
      "group.");
  add_decode_options(cmd, *args);
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option(
         "--format", args->format,
         "Output format: obj, ply, or glb (glTF 2.0 binary: one file per key-frame group, its frames "
         "animated; see export for one file)")
      ->capture_default_str();
  cmd->add_flag("--no-textures", args->no_textures,
                "Do not decode the texture track (by default each frame's texture is written as "
                "OUTDIR/%05d.png, named by its MTL; a glTF embeds it)");
  add_glb_options(cmd, args->glb);
  cmd->callback([args] { run_decode(*args); });
}

}  // namespace tempomesh::cli
