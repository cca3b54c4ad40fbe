// tempomesh export: a stream or a package as one glTF 2.0 binary (decode's glTF writer into one
// file, io/glb_writer.h).
#include "commands.h"

#include <memory>

namespace tempomesh::cli {

void add_export(CLI::App& app) {
  auto args = std::make_shared<DecodeArgs>();
  args->format = "glb";
  args->export_file = true;
  CLI::App* cmd =
      app.add_subcommand("export",
                         "Decode a stream into one glTF 2.0 binary (.glb) that plays in Blender, "
                         "three.js and Unity: every key-frame group a mesh, its frames animated, one "
                         "after another on one timeline.");
  add_decode_options(cmd, *args);
  cmd->add_option("-o,--output", args->output, "Output file (.glb)")->required();
  cmd->add_flag("--no-textures", args->no_textures, "Leave the textures out");
  add_glb_options(cmd, args->glb);
  cmd->callback([args] { run_decode(*args); });
}

}  // namespace tempomesh::cli
