// libFuzzer target for the mesh readers (scripts/fuzz.sh builds one binary per
// format with TEMPOMESH_FUZZ_EXT set to ".obj", ".ply", ".off", ".gltf", ".glb"
// or ".drc", or ".png" for the texture image decoder, PNG and JPEG). The input is written to a file of that
// extension and read with read_mesh; for glTF the animation is baked at its first and last frame too. For
// OBJ, the bytes after a line "#mtl" are written as "m.mtl" beside it (the seeds say "mtllib m.mtl"). A
// reader may refuse the input with tempomesh::Error; anything else (another exception, a crash, a leak, a
// time-out, memory out of proportion) is a finding.
#include "tempomesh/core/error.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#ifndef TEMPOMESH_FUZZ_EXT
#error "TEMPOMESH_FUZZ_EXT must name the format, e.g. \".obj\""
#endif

namespace {

const std::filesystem::path& folder() {
  static const std::filesystem::path dir = [] {
    const char* shm = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    std::filesystem::path d = std::filesystem::path(shm) / ("tempomesh-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void write(const std::filesystem::path& path, std::string_view bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) std::abort();
  std::fclose(f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tempomesh;
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const std::filesystem::path file = folder() / (std::string("in") + TEMPOMESH_FUZZ_EXT);
  const std::string_view ext = TEMPOMESH_FUZZ_EXT;
  std::string_view mtl;
  if (ext == ".obj") {
    const std::size_t at = bytes.find("\n#mtl\n");
    if (at != std::string_view::npos) {
      mtl = bytes.substr(at + 6);
      bytes = bytes.substr(0, at + 1);
    }
    write(folder() / "m.mtl", mtl);
  }
  if (ext == ".png") {  // texture images: PNG and JPEG, told apart by content
    try {
      (void)decode_image(std::string(bytes), "in.png");
    } catch (const Error&) {
    }
    return 0;
  }
  write(file, bytes);
  try {
    const Mesh mesh = read_mesh(file);
    if (ext == ".gltf" || ext == ".glb") {
      const GltfAnimation anim(file);
      const std::size_t frames = anim.frame_count();
      (void)anim.frame(0);
      if (frames > 1) (void)anim.frame(frames - 1);
    }
    (void)mesh;
  } catch (const Error&) {
    // refused with a message: fine
  }
  return 0;
}
