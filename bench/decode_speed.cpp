// The web player's decoding path (web/wasm/decoder.cpp: segment -> grid
// positions -> float32 render positions split by UV) built natively, timed on
// a stream: the native side of bench/wasm_vs_native.sh, whose WebAssembly side
// (bench/wasm_speed.mjs) runs the very same C++ compiled by emscripten.
//   decode_speed STREAM.tmv [REPEATS]   prints: frames, best seconds, ms per frame
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <vector>

struct Decoder;
extern "C" {
Decoder* tm_open(const std::uint8_t* data, std::uint32_t size);
void tm_close(Decoder* d);
void tm_info(const Decoder* d, double* out);
int tm_decode_segment(Decoder* d, std::uint32_t s);
void tm_counts(const Decoder* d, std::uint32_t* out);
const char* tm_error();
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: decode_speed STREAM.tmv [REPEATS]\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  Decoder* d = tm_open(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  if (!d) {
    std::fprintf(stderr, "%s: %s\n", argv[1], tm_error());
    return 1;
  }
  double info[13];
  tm_info(d, info);
  const auto segments = static_cast<std::uint32_t>(info[1]);
  double best = 1e30;
  std::uint64_t frames = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    frames = 0;
    for (std::uint32_t s = 0; s < segments; ++s) {
      if (tm_decode_segment(d, s) != 0) {
        std::fprintf(stderr, "%s\n", tm_error());
        return 1;
      }
      std::uint32_t c[4];
      tm_counts(d, c);
      frames += c[0];
    }
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  tm_close(d);
  std::printf("native frames %llu best_s %.4f ms_per_frame %.3f\n", static_cast<unsigned long long>(frames),
              best, 1000.0 * best / static_cast<double>(frames));
  return 0;
}
