// The sound track kept (issue 38): a decoded sound against its input, aligned by
// cross-correlation, and decodes that start at each group against the whole decode.
//   sound_sync INPUT DECODED.wav [--offset SECONDS] [--stream S.tmv] [--max-lag-ms M]
// prints JSON: the lag (ms), the level difference (dB) and the SNR of DECODED against INPUT
// (resampled to 48 kHz, from --offset on: where frame 0 sits); with --stream, for every group k
// of S, the sound of a decode that starts at k's first frame against the whole decode's
// samples there (the largest difference: 0 when a group needs nothing before it).
#include "tempomesh/audio/sound.h"
#include "tempomesh/core/error.h"
#include "tempomesh/pipeline/source.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

using namespace tempomesh;

namespace {

struct NoFrames : FrameWriter {
  void frame(std::size_t, const Mesh&, const Image*) override {}
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: sound_sync INPUT DECODED.wav [--offset S] [--stream S.tmv] [--max-lag-ms M]\n");
    return 2;
  }
  double offset = 0.0, max_lag_ms = 20.0;
  std::string stream;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--offset")
      offset = std::stod(argv[i + 1]);
    else if (a == "--stream")
      stream = argv[i + 1];
    else if (a == "--max-lag-ms")
      max_lag_ms = std::stod(argv[i + 1]);
  }
  try {
    Sound input = resample(read_sound(argv[1]), 48000);
    const Sound decoded = read_sound(argv[2]);
    const auto skip =
        static_cast<std::size_t>(std::llround(offset * 48000)) * static_cast<std::size_t>(input.channels);
    input.samples.erase(input.samples.begin(), input.samples.begin() + static_cast<std::ptrdiff_t>(std::min(
                                                                           skip, input.samples.size())));
    if (input.channels != decoded.channels) throw Error("the input and the decoded sound differ in channels");
    const SoundComparison c = compare_sound(input, decoded, std::lround(max_lag_ms * 48));
    nlohmann::json j = {{"input", argv[1]},
                        {"decoded", argv[2]},
                        {"input_seconds", input.seconds()},
                        {"decoded_seconds", decoded.seconds()},
                        {"channels", decoded.channels},
                        {"lag_ms", static_cast<double>(c.lag) / 48.0},
                        {"level_db", c.level_db},
                        {"snr_db", c.snr_db}};
    if (!stream.empty()) {
      SourceOptions o;
      FrameSource source = FrameSource::open(stream, o);
      NoFrames none;
      const SourceRead whole = source.read(0, source.info().frames - 1, none);
      double worst = 0.0;
      nlohmann::json groups = nlohmann::json::array();
      for (const FrameGroup& g : source.info().groups) {
        const SourceSound part = source.sound(g.first_frame, source.info().frames - 1);
        const std::size_t at = whole.sound.samples.size() - part.sound.samples.size();
        double d = part.sound.samples.size() <= whole.sound.samples.size() ? 0.0 : 1.0;
        for (std::size_t i = 0; i < part.sound.samples.size() && d < 1.0; ++i)
          d = std::max(d, std::abs(static_cast<double>(part.sound.samples[i]) - whole.sound.samples[at + i]));
        worst = std::max(worst, d);
        groups.push_back({{"first_frame", g.first_frame}, {"max_difference", d}});
      }
      j["starts_at_each_group"] = {{"groups", groups.size()}, {"max_difference", worst}};
    }
    std::printf("%s\n", j.dump(2).c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "sound_sync: %s\n", e.what());
    return 1;
  }
  return 0;
}
