// Re-baking speed and agreement (docs/BENCHMARKS.md, "Texture transfer"): each
// tracked frame that `tempomesh track` wrote (the key's connectivity and UVs at
// that frame's positions) baked from its captured frame's texture onto the
// key's atlas, in one run: the frame's tree (TriangleBvh), the walk's set-up,
// the default bake (walks) and the exact one (a tree query per texel), and the
// PSNR of the first against the second.
// Usage: bake TRACKED_DIR FRAMES_DIR TEXTURES_DIR --frames 1,2,3 [--uv-from-top] [--size N]
//        [--repeats 3] [--threads N] [--out DIR (both bakes and their difference as PNG)]
//        [--walks-only (no exact bake, for profiling)]
#include "tempomesh/texture/bake.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/image.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/walk.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace tempomesh;
namespace fs = std::filesystem;

namespace {

/// The file of `dir` whose stem is frame `i` (00012.obj, 12.png, ...).
fs::path frame_file(const fs::path& dir, std::size_t i) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string stem = e.path().stem().string();
    if (e.path().extension() == ".mtl" || stem.empty() ||
        !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    if (std::stoul(stem) == i) return e.path();
  }
  throw Error(fmt::format("{}: no file for frame {}", dir.string(), i));
}

template <typename Fn>
double best_of(int repeats, Fn&& fn) {
  double best = repeats > 0 ? 1e300 : 0.0;
  for (int r = 0; r < repeats; ++r) {
    const auto t = std::chrono::steady_clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) try {
  std::vector<std::string> dirs;
  std::vector<std::size_t> frames;
  bool uv_from_top = false, walks_only = false;
  int size = 0, repeats = 3;
  std::string out_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw Error(a + ": a value is missing");
      return argv[++i];
    };
    if (a == "--frames") {
      std::stringstream ss(next());
      for (std::string t; std::getline(ss, t, ',');) frames.push_back(std::stoul(t));
    } else if (a == "--uv-from-top") {
      uv_from_top = true;
    } else if (a == "--size") {
      size = std::stoi(next());
    } else if (a == "--repeats") {
      repeats = std::max(1, std::stoi(next()));
    } else if (a == "--walks-only") {  // for profiling
      walks_only = true;
    } else if (a == "--out") {
      out_dir = next();
    } else if (a == "--threads") {
      set_thread_count(std::stoul(next()));
    } else {
      dirs.push_back(a);
    }
  }
  if (dirs.size() != 3 || frames.empty())
    throw Error("usage: bake TRACKED_DIR FRAMES_DIR TEXTURES_DIR --frames 1,2,3 [--uv-from-top] [--size N]");
  fmt::print("{} threads, best of {} runs (seconds)\n", thread_count(), repeats);
  fmt::print(
      "| frame | tree | walker set-up | bake (walks) | bake (exact) | exact / walks | texels | searched | "
      "walks vs exact (Y) |\n|---|---|---|---|---|---|---|---|---|\n");
  double sum_walk = 0, sum_exact = 0, sum_tree = 0;
  for (const std::size_t i : frames) {
    const Mesh tracked = read_mesh(frame_file(dirs[0], i));
    ReadOptions ro;
    ro.uv_from_top = uv_from_top;
    const Mesh frame = read_mesh(frame_file(dirs[1], i), ro);
    const Image texture = read_image(frame_file(dirs[2], i));
    const int w = size > 0 ? size : texture.width, h = size > 0 ? size : texture.height;
    std::unique_ptr<TriangleBvh> bvh;
    const double tree = best_of(repeats, [&] { bvh = std::make_unique<TriangleBvh>(frame, false); });
    const double walker = best_of(repeats, [&] { const FaceWalker wk(frame); });
    Image baked[2];
    BakeReport report[2];
    double seconds[2];
    for (const bool exact : {false, true}) {
      BakeOptions o;
      o.exact = exact;
      const KeyAtlas atlas(tracked, w, h, o);
      seconds[exact] = best_of(exact && walks_only ? 0 : repeats, [&] {
        baked[exact] = atlas.bake(tracked.positions, frame, *bvh, texture, nullptr, &report[exact]);
      });
    }
    const double psnr = walks_only ? 0.0 : ycbcr_psnr(baked[1], baked[0])[0];
    if (!out_dir.empty()) {  // both bakes, and where they differ (the difference times 8, on grey)
      Image diff(w, h);
      for (std::size_t k = 0; k < diff.rgb.size(); ++k)
        diff.rgb[k] = static_cast<std::uint8_t>(
            std::clamp(128 + 8 * (int{baked[0].rgb[k]} - int{baked[1].rgb[k]}), 0, 255));
      for (const auto& [name, image] :
           {std::pair{"walk", &baked[0]}, {"exact", &baked[1]}, {"diff", &diff}}) {
        const std::string png = encode_png(*image);
        std::ofstream(fs::path(out_dir) / fmt::format("{:05d}_{}.png", i, name), std::ios::binary)
            .write(png.data(), static_cast<std::streamsize>(png.size()));
      }
    }
    fmt::print("| {} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:.1f}x | {} | {} | {:.1f} dB |\n", i, tree,
               walker, seconds[0], seconds[1], seconds[1] / seconds[0], report[0].covered, report[0].searched,
               psnr);
    sum_walk += seconds[0];
    sum_exact += seconds[1];
    sum_tree += tree;
  }
  const double n = static_cast<double>(frames.size());
  fmt::print("mean: tree {:.4f} s, bake (walks) {:.4f} s, exact {:.4f} s ({:.1f}x)\n", sum_tree / n,
             sum_walk / n, sum_exact / n, sum_exact / sum_walk);
  return 0;
} catch (const std::exception& e) {
  fmt::print(stderr, "bake: {}\n", e.what());
  return 1;
}
