// libFuzzer target for what a packaged stream's reader and server parse from
// the network (scripts/fuzz.sh, target "package"); the first byte picks:
//   0: a manifest (stream/manifest.cpp, parse_manifest), and what it parsed written back and parsed again;
//   1: a Range header against a file size (8 bytes, then the header) (serve/serve.cpp);
//   2: a request path resolved under /usr/share/doc (serve/serve.cpp).
// Invariants are checked: ranges inside the file and in order, paths inside the root.
#include "tempomesh/core/error.h"
#include "tempomesh/serve/serve.h"
#include "tempomesh/stream/manifest.h"

#include <cstddef>
#include <cstdint>
#include <string>

using namespace tempomesh;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 3) {
    case 0:
      try {
        const PackageManifest m = parse_manifest(rest, "fuzz");
        std::size_t frames = 0;
        for (const auto& g : m.groups) frames += g.frames;
        if (frames != m.frames) __builtin_trap();
        for (const auto& r : m.renditions)
          if (r.geometry.size() != m.groups.size()) __builtin_trap();
        // What is accepted is written back as it was read (the rates as they stand).
        const PackageManifest again = parse_manifest(write_manifest(m), "fuzz again");
        if (again.frames != m.frames || again.groups.size() != m.groups.size() ||
            again.renditions.size() != m.renditions.size() || again.chunk != m.chunk ||
            again.units != m.units)
          __builtin_trap();
        for (std::size_t k = 0; k < m.renditions.size(); ++k)
          if (again.renditions[k].tolerance != m.renditions[k].tolerance ||
              again.renditions[k].bandwidth_bps != m.renditions[k].bandwidth_bps ||
              again.renditions[k].geometry.size() != m.renditions[k].geometry.size())
            __builtin_trap();
      } catch (const Error&) {
      }
      break;
    case 1: {
      if (rest.size() < 8) return 0;
      std::uint64_t file = 0;
      for (int i = 7; i >= 0; --i)
        file = (file << 8) | static_cast<std::uint8_t>(rest[static_cast<std::size_t>(i)]);
      const auto ranges = parse_byte_ranges(std::string_view(rest).substr(8), file);
      if (ranges)
        for (const ByteRange& r : *ranges)
          if (r.first > r.last || r.last >= file) __builtin_trap();
      break;
    }
    default: {
      static const std::filesystem::path root = std::filesystem::canonical("/usr/share/doc");
      const auto file = resolve_request_path(root, rest);
      if (file && file->string().rfind(root.string() + "/", 0) != 0) __builtin_trap();
      break;
    }
  }
  return 0;
}
