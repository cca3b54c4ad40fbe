// tempomesh sample: writes the built-in synthetic capture sequence.
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/sample/sample.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <memory>

namespace tempomesh::cli {

void add_sample(CLI::App& app) {
  struct Args {
    std::string out;
    SampleOptions options;
    bool json = false, no_sound = false;
    OverwritePolicy overwrite;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "sample",
      "Write the built-in sample capture: an articulated figure (mm, Y up) polygonized anew every\n"
      "frame, as DIR/frames/%05d.obj with UVs and texture.png, plus the ground truth\n"
      "DIR/rest/%05d.ply (each vertex's rest-pose point), its sound DIR/audio.wav (a click at\n"
      "each foot strike: a truth for sync) and DIR/sample.json.");
  cmd->add_option("-o,--output", args->out, "Output folder (created)")->required();
  cmd->add_option("--frames", args->options.frames, "Number of frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--faces", args->options.target_faces, "Approximate faces per frame")
      ->capture_default_str()
      ->check(CLI::Range(500, 5000000));
  cmd->add_option("--fps", args->options.fps, "Frames per second")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--motion", args->options.motion, "Scale of the joint angles (0 = still)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3.0));
  cmd->add_option("--texture-size", args->options.texture_size, "Texture atlas side, pixels")
      ->capture_default_str()
      ->check(CLI::Range(16, 8192));
  cmd->add_flag(
      "--frame-textures", args->options.frame_textures,
      "Every frame its own UV layout and texture (DIR/frames/%05d.png), painted from a colour field on "
      "the rest surface with a brightness that varies over time: an exact truth for texture transfer");
  cmd->add_flag("--no-sound", args->no_sound, "No sound track (DIR/audio.wav)");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] {
    args->options.sound = !args->no_sound;
    check_outputs(sample_files(args->out, args->options), {}, args->overwrite);
    const auto start = std::chrono::steady_clock::now();
    ProgressBar bar("sample", args->options.frames);
    const SampleWriteResult r = write_sample(args->out, args->options, [&](std::size_t done) {
      note(fmt::format("sample: frame {} of {} written", done, args->options.frames));
      bar.update(done);
    });
    bar.finish();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (args->json) {
      const nlohmann::json j = {
          {"output", args->out},
          {"frames", r.frames},
          {"vertices_min", r.min_vertices},
          {"vertices_max", r.max_vertices},
          {"faces_min", r.min_faces},
          {"faces_max", r.max_faces},
          {"units", "mm"},
          {"grid_spacing", r.grid_spacing},
          {"sound", args->options.sound
                        ? nlohmann::json((std::filesystem::path(args->out) / "audio.wav").string())
                        : nlohmann::json(nullptr)},
          {"click_frames", args->options.sound ? nlohmann::json(sample_click_frames(args->options))
                                               : nlohmann::json(nullptr)},
          {"seconds", seconds}};
      print_json(j);
    } else {
      std::printf(
          "%s",
          fmt::format("wrote {} frames to {} ({}-{} vertices, {}-{} faces, grid {:.2f} mm) in {:.1f} s\n",
                      r.frames, args->out, r.min_vertices, r.max_vertices, r.min_faces, r.max_faces,
                      r.grid_spacing, seconds)
              .c_str());
    }
  });
}

}  // namespace tempomesh::cli
