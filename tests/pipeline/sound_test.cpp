// The sound track through the pipeline: the driver codes each group's span of a sound file
// (pipeline/driver.h), the stream carries it, the one source decodes a range's sound in step
// with its frames (pipeline/source.h), and chunks join without a gap (codec/concat.h). The
// sample's clicks, each at a known frame's time, are the truth for sync.
#include "tempomesh/audio/sound.h"
#include "support/shapes.h"
#include "tempomesh/codec/concat.h"
#include "tempomesh/core/error.h"
#include "tempomesh/package/package_concat.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/sample/sample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <sys/stat.h>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

/// Where the clicks start in `sound` (mono or the first channel): each first sample above
/// `threshold` at least 0.2 s after the one before.
std::vector<std::size_t> click_onsets(const Sound& sound, double threshold = 0.25) {
  std::vector<std::size_t> out;
  const auto c = static_cast<std::size_t>(sound.channels);
  for (std::size_t i = 0; i < sound.frames(); ++i)
    if (std::abs(sound.samples[i * c]) > threshold &&
        (out.empty() || i > out.back() + static_cast<std::size_t>(sound.rate / 5)))
      out.push_back(i);
  return out;
}

struct Collect : FrameWriter {
  std::vector<std::size_t> frames;
  void frame(std::size_t f, const Mesh&, const Image*) override { frames.push_back(f); }
};

/// The sample (50 frames at 30 fps: clicks at frames 15 and 45) encoded with its sound, in
/// groups of 10 frames.
struct SoundInputs {
  test::TempDir dir;
  SampleOptions so;
  EncodeOptions eo;
  fs::path stream;
  SoundInputs() {
    so.frames = 50;
    so.target_faces = 500;  // the fewest the sample makes: what is tested is the sound
    so.texture_size = 64;
    write_sample(dir / "s", so);
    eo.track.key_interval = 10;  // the schedule alone: keys at frames 0, 10, 20, ...
    eo.track.key_topology = false;
    eo.track.max_error = 1e9;
    eo.track.max_error_share = 1.0;
    eo.sound.file = dir / "s" / "audio.wav";
    stream = dir / "s.tmv";
    (void)encode_sequence(Sequence::open((dir / "s/frames").string()), stream, eo);
  }
};

SoundInputs& inputs() {
  static SoundInputs in;
  return in;
}

SourceRead read_range(const fs::path& stream, std::size_t first, std::size_t last, bool skip = false,
                      std::size_t every = 1) {
  SourceOptions o;
  o.skip_damaged = skip;
  o.every = every;
  FrameSource source = FrameSource::open(stream.string(), o);
  Collect c;
  return source.read(first, last, c);
}

TEST(SoundTrack, TheDecodedSoundIsTheInputsInStepAndAtItsLevel) {
  const SoundInputs& in = inputs();
  const StreamReader r = StreamReader::open(in.stream);
  ASSERT_TRUE(r.info().has_sound());
  EXPECT_EQ(r.info().sound.channels, 1);
  EXPECT_EQ(r.info().sound.samples, 50u * 1600);  // 50 frames at 30 fps
  EXPECT_EQ(r.segments().size(), 5u);
  const SourceRead all = read_range(in.stream, 0, 49);
  ASSERT_EQ(all.sound.frames(), 50u * 1600);
  const Sound input = read_sound(in.dir / "s" / "audio.wav");
  const SoundComparison c = compare_sound(input, all.sound, 96);  // 2 ms either way: the bound is 1 ms
  EXPECT_LE(std::abs(c.lag), 48);                                 // 1 ms
  EXPECT_NEAR(c.level_db, 0.0, 0.5);
  // Each click at its frame's time: within a millisecond (the truth is exact).
  const std::vector<std::size_t> clicks = click_onsets(all.sound);
  const std::vector<std::size_t> truth = sample_click_frames(in.so);
  ASSERT_EQ(clicks.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_NEAR(static_cast<double>(clicks[k]), static_cast<double>(truth[k] * 1600), 48.0) << "click " << k;
  // Its rate: at most the target's, plus the pre-roll of each group.
  EXPECT_LT(8e-3 * static_cast<double>(r.info().sound.bytes) / (50 / 30.0), 1.3 * 48);
}

TEST(SoundTrack, ARangeStartingAnywhereHasTheWholeDecodesSamples) {
  const SoundInputs& in = inputs();
  const SourceRead all = read_range(in.stream, 0, 49);
  for (const auto& [first, last] :
       std::vector<std::pair<std::size_t, std::size_t>>{{10, 29}, {20, 49}, {13, 27}, {49, 49}}) {
    const SourceRead part = read_range(in.stream, first, last);
    ASSERT_EQ(part.sound.frames(), (last + 1 - first) * 1600) << first;
    for (std::size_t i = 0; i < part.sound.frames(); ++i)
      ASSERT_EQ(part.sound.samples[i], all.sound.samples[first * 1600 + i])
          << "frames " << first << "-" << last << " sample " << i;
  }
  // Every N-th frame: the sound is still the range's, at normal speed.
  const SourceRead every = read_range(in.stream, 0, 49, false, 3);
  EXPECT_EQ(every.written, 17u);
  EXPECT_EQ(every.sound.samples, all.sound.samples);
}

TEST(SoundTrack, ADamagedGroupIsSilenceAndTheOthersStayInStep) {
  const SoundInputs& in = inputs();
  const StreamReader r = StreamReader::open(in.stream);
  const SourceRead all = read_range(in.stream, 0, 49);
  std::ifstream f(in.stream, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  // Group 2's sound block damaged (a byte of its packets): silence there, the frames all decode.
  {
    std::vector<char> b = bytes;
    const SegmentInfo& s = r.segments()[2];
    b[s.offset + s.bytes + s.sound_bytes - 3] ^= 0x10;
    const fs::path damaged = in.dir / "sound_damaged.tmv";
    std::ofstream(damaged, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    EXPECT_THROW(read_range(damaged, 0, 49), DecodeError);
    const SourceRead read = read_range(damaged, 0, 49, true);
    EXPECT_EQ(read.written, 50u);
    ASSERT_EQ(read.sound_damaged.size(), 1u);
    EXPECT_EQ(read.sound_damaged[0].first_frame, 20u);
    ASSERT_EQ(read.sound.frames(), all.sound.frames());
    for (std::size_t i = 0; i < read.sound.frames(); ++i)
      ASSERT_EQ(read.sound.samples[i], i >= 20 * 1600 && i < 30 * 1600 ? 0.0f : all.sound.samples[i]) << i;
  }
  // Group 1's geometry damaged: its frames and its sound are left out together.
  {
    std::vector<char> b = bytes;
    const SegmentInfo& s = r.segments()[1];
    b[s.offset + s.bytes / 2] ^= 0x10;
    const fs::path damaged = in.dir / "geometry_damaged.tmv";
    std::ofstream(damaged, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    const SourceRead read = read_range(damaged, 0, 49, true);
    EXPECT_EQ(read.written, 40u);
    ASSERT_EQ(read.sound.frames(), all.sound.frames());
    for (std::size_t i = 0; i < read.sound.frames(); ++i)
      ASSERT_EQ(read.sound.samples[i], i >= 10 * 1600 && i < 20 * 1600 ? 0.0f : all.sound.samples[i]) << i;
  }
}

TEST(SoundTrack, ChunksJoinWithoutAGap) {
  SoundInputs& in = inputs();
  const Sequence seq = Sequence::open((in.dir / "s/frames").string());
  std::vector<fs::path> chunks;
  for (const auto& [a, b] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 19}, {20, 34}, {35, 49}}) {
    chunks.push_back(in.dir / ("chunk_" + std::to_string(a) + ".tmv"));
    (void)encode_sequence(seq.select(FrameRange{a, b, 1}), chunks.back(), in.eo);
  }
  const fs::path joined = in.dir / "joined.tmv";
  (void)concat_streams(chunks, joined);
  const StreamReader r = StreamReader::open(joined);
  ASSERT_TRUE(r.info().has_sound());
  EXPECT_EQ(r.info().version_minor, 3);
  EXPECT_EQ(r.info().sound.samples, 50u * 1600);
  std::uint64_t next = 0;
  for (const SegmentInfo& s : r.segments()) {
    EXPECT_EQ(s.sound_first_sample, next);
    next += s.sound_samples;
  }
  const SourceRead read = read_range(joined, 0, 49);
  const SourceRead whole = read_range(in.stream, 0, 49);
  ASSERT_EQ(read.sound.frames(), whole.sound.frames());
  // The chunks' groups are not the whole encode's, so the coding differs; in step and level
  // with the input all the same, every click where it belongs.
  const Sound input = read_sound(in.dir / "s" / "audio.wav");
  const SoundComparison c = compare_sound(input, read.sound, 96);  // 2 ms either way: the bound is 1 ms
  EXPECT_LE(std::abs(c.lag), 48);
  EXPECT_NEAR(c.level_db, 0.0, 0.5);
  const std::vector<std::size_t> clicks = click_onsets(read.sound), truth = click_onsets(whole.sound);
  ASSERT_EQ(clicks.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_NEAR(static_cast<double>(clicks[k]), static_cast<double>(truth[k]), 48.0) << "click " << k;
  // A chunk with a sound track does not join one without.
  EncodeOptions silent = in.eo;
  silent.sound = {};
  const fs::path quiet = in.dir / "quiet.tmv";
  (void)encode_sequence(seq.select(FrameRange{20, 34, 1}), quiet, silent);
  EXPECT_THROW(concat_streams({chunks[0], quiet}, in.dir / "mixed.tmv"), Error);
}

TEST(SoundTrack, APackageHasOneSoundTrackForEveryRendition) {
  SoundInputs& in = inputs();
  const Sequence seq = Sequence::open((in.dir / "s/frames").string());
  PackageOptions po;
  po.run = in.eo;
  po.ladder = {{1.0, 2.5e-4, 64, 200}, {0.5, 1e-3, 32, 60}};
  const fs::path pkg = in.dir / "pkg";
  (void)package_sequence(seq, pkg, po);
  const PackageManifest m = read_manifest(pkg);
  EXPECT_EQ(m.version, m.front ? "1.3" : "1.2");  // a sound track, and a front where found
  ASSERT_TRUE(m.sound);
  EXPECT_EQ(m.sound->channels, 1);
  ASSERT_EQ(m.sound->files.size(), m.groups.size());
  std::uint64_t sound = 0;
  for (const PackageFile& f : m.sound->files) {
    EXPECT_EQ(f.url.rfind("audio/", 0), 0u);
    EXPECT_TRUE(fs::exists(pkg / f.url));
    sound += f.bytes;
  }
  const double seconds = 50 / 30.0;
  EXPECT_EQ(m.sound->bps,
            static_cast<std::uint64_t>(std::llround(8.0 * static_cast<double>(sound) / seconds)));
  // Counted in every rendition's rate: the sound's and the geometry's together.
  for (const PackageManifest::Rendition& r : m.renditions) {
    std::uint64_t geometry = 0;
    for (const PackageFile& f : r.geometry) geometry += f.bytes;
    EXPECT_NEAR(static_cast<double>(r.average_bandwidth_bps),
                8.0 * static_cast<double>(geometry + sound) / seconds, 1.0)
        << r.id;
  }
  // Each rendition decodes to the stream's sound, sample for sample (the same groups, coded once).
  const SourceRead stream = read_range(in.stream, 0, 49);
  for (std::size_t k = 0; k < m.renditions.size(); ++k) {
    SourceOptions o;
    o.rendition = k;
    FrameSource source = FrameSource::open(pkg.string(), o);
    EXPECT_EQ(source.info().sound.channels, 1);
    Collect c;
    EXPECT_EQ(source.read(0, 49, c).sound.samples, stream.sound.samples) << "rendition " << k;
  }
  // A damaged sound file: the group's sound is silence, its frames decode.
  {
    std::fstream f(pkg / m.sound->files[1].url, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(60);
    f.put('\x55');
  }
  SourceOptions skip;
  skip.skip_damaged = true;
  FrameSource source = FrameSource::open(pkg.string(), skip);
  Collect c;
  const SourceRead read = source.read(0, 49, c);
  EXPECT_EQ(read.written, 50u);
  ASSERT_EQ(read.sound_damaged.size(), 1u);
  EXPECT_NE(read.sound_damaged[0].error.find("SHA-256"), std::string::npos) << read.sound_damaged[0].error;
  // Packages of chunks join with their sound, renumbered to run on without a gap (one
  // rendition each: the sound is the same for every one).
  std::vector<fs::path> parts;
  po.ladder.resize(1);
  for (const auto& [a, b] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 24}, {25, 49}}) {
    parts.push_back(in.dir / ("pkg_" + std::to_string(a)));
    (void)package_sequence(seq.select(FrameRange{a, b, 1}), parts.back(), po);
  }
  const fs::path joined = in.dir / "pkg_joined";
  (void)concat_packages(parts, joined);
  const PackageManifest j = read_manifest(joined);
  ASSERT_TRUE(j.sound);
  EXPECT_EQ(j.sound->files.size(), j.groups.size());
  FrameSource js = FrameSource::open(joined.string());
  Collect jc;
  const SourceRead jr = js.read(0, 49, jc);
  EXPECT_TRUE(jr.sound_damaged.empty());
  ASSERT_EQ(jr.sound.frames(), 50u * 1600);
  const Sound input = read_sound(in.dir / "s" / "audio.wav");
  const SoundComparison cmp = compare_sound(input, jr.sound, 96);  // 2 ms either way: the bound is 1 ms
  EXPECT_LE(std::abs(cmp.lag), 48);
  EXPECT_NEAR(cmp.level_db, 0.0, 0.5);
}

TEST(SoundTrack, EveryNthFrameKeepsTheSoundAtItsSpeed) {
  // Every 2nd frame: the stream plays at 15 fps, each frame at its input frame's time, so the
  // sound keeps its speed and its clicks their times.
  SoundInputs& in = inputs();
  EncodeOptions eo = in.eo;
  eo.fps = 15.0;
  eo.track.key_interval = 5;
  const fs::path out = in.dir / "every2.tmv";
  (void)encode_sequence(Sequence::open((in.dir / "s/frames").string()).select(FrameRange{0, 49, 2}), out, eo);
  const StreamReader r = StreamReader::open(out);
  EXPECT_EQ(r.info().frames, 25u);
  EXPECT_EQ(r.info().fps, 15.0);
  EXPECT_EQ(r.info().sound.samples, 50u * 1600);  // the input's 50 frames' time
  const SourceRead read = read_range(out, 0, 24);
  ASSERT_EQ(read.sound.frames(), 50u * 1600);
  const std::vector<std::size_t> clicks = click_onsets(read.sound);
  ASSERT_EQ(clicks.size(), 2u);
  EXPECT_NEAR(static_cast<double>(clicks[0]), 15.0 * 1600, 48.0);
  EXPECT_NEAR(static_cast<double>(clicks[1]), 45.0 * 1600, 48.0);
}

TEST(SoundTrack, SoundThatIsNotThereOrShortIsSaidSo) {
  SoundInputs& in = inputs();
  const Sequence seq = Sequence::open((in.dir / "s/frames").string()).select(FrameRange{0, 9, 1});
  EncodeOptions eo = in.eo;
  const fs::path out = in.dir / "bad.tmv";
  // Not sound: a one-line error naming the file, nothing written.
  eo.sound.file = in.dir / "s" / "sample.json";
  try {
    (void)encode_sequence(seq, out, eo);
    ADD_FAILURE() << "a JSON file was taken for sound";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("sample.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  // A FIFO is refused, never waited on.
  const fs::path fifo = in.dir / "fifo.wav";
  if (mkfifo(fifo.c_str(), 0600) == 0) {
    eo.sound.file = fifo;
    EXPECT_THROW((void)encode_sequence(seq, out, eo), IoError);
    EXPECT_FALSE(fs::exists(out));
  }
  // Shorter than the frames: padded with silence (a warning), the frames' span kept.
  Sound shorter = read_sound(in.dir / "s" / "audio.wav");
  shorter.samples.resize(5 * 1600);
  const std::vector<std::uint8_t> wav = wav_bytes(shorter);
  std::ofstream(in.dir / "short.wav", std::ios::binary)
      .write(reinterpret_cast<const char*>(wav.data()), static_cast<std::streamsize>(wav.size()));
  eo.sound.file = in.dir / "short.wav";
  (void)encode_sequence(seq, out, eo);
  const SourceRead read = read_range(out, 0, 9);
  ASSERT_EQ(read.sound.frames(), 10u * 1600);
  double late = 0.0;
  for (std::size_t i = 5 * 1600 + 960; i < read.sound.frames(); ++i)
    late = std::max(late, std::abs(static_cast<double>(read.sound.samples[i])));
  EXPECT_LT(late, 2e-3);
}

}  // namespace
}  // namespace tempomesh
