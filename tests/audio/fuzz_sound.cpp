// libFuzzer target for the sound decoders (scripts/fuzz.sh builds and runs it). The first
// byte picks what the rest is fed to:
//   0: a sound file, through libsndfile (decode_sound_file: WAV, FLAC, Ogg, MP3, ...), then
//      resampled to 48 kHz as `encode --audio` does;
//   1: a .tmv stream whose sound blocks are parsed and their packets decoded by libopus
//      (decode_segment_sound), every one.
#include "tempomesh/audio/opus.h"
#include "tempomesh/audio/sound.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"

#include <cstddef>
#include <cstdint>
#include <vector>

using namespace tempomesh;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const unsigned mode = data[0] % 2;
  ++data;
  --size;
  try {
    if (mode == 0) {
      const Sound s = decode_sound_file(data, size, "fuzz");
      if (s.frames() <= 96000) (void)resample(s, kSoundRate);  // a short one: resampling is not the target
    } else {
      const StreamReader r = StreamReader::from_memory(std::vector<std::uint8_t>(data, data + size), "fuzz");
      for (std::size_t i = 0; i < r.segments().size() && r.info().has_sound(); ++i) {
        try {
          (void)decode_segment_sound(r.segment_sound(i), "fuzz");
        } catch (const DecodeError&) {
        }
      }
    }
  } catch (const DecodeError&) {
  } catch (const IoError&) {
  }
  return 0;
}
