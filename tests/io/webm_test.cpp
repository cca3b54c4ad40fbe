// WebM files (io/webm.h), read back by libwebm's own parser (Debian's libwebm: BSD): the EBML
// header, the tracks with their codec set-ups, every block in its track with its time and key
// flag, clusters at the video key frames.
#include "tempomesh/io/webm.h"

#include "tempomesh/core/error.h"

#include <gtest/gtest.h>
#include <webm/buffer_reader.h>
#include <webm/callback.h>
#include <webm/webm_parser.h>

#include <map>

namespace tempomesh {
namespace {

/// What the parser saw.
struct Seen : webm::Callback {
  std::string doc_type;
  double duration_ms = 0, scale = 0;
  std::map<std::uint64_t, webm::TrackEntry> tracks;
  struct Block {
    std::uint64_t track;
    std::int64_t ms;
    bool key;
    std::vector<std::uint8_t> data;
  };
  std::vector<Block> blocks;
  std::int64_t cluster_ms = 0;
  int clusters = 0;
  webm::Status OnEbml(const webm::ElementMetadata&, const webm::Ebml& e) override {
    doc_type = e.doc_type.value();
    return webm::Status(webm::Status::kOkCompleted);
  }
  webm::Status OnInfo(const webm::ElementMetadata&, const webm::Info& i) override {
    duration_ms = i.duration.value();
    scale = static_cast<double>(i.timecode_scale.value());
    return webm::Status(webm::Status::kOkCompleted);
  }
  webm::Status OnTrackEntry(const webm::ElementMetadata&, const webm::TrackEntry& t) override {
    tracks[t.track_number.value()] = t;
    return webm::Status(webm::Status::kOkCompleted);
  }
  webm::Status OnClusterBegin(const webm::ElementMetadata&, const webm::Cluster& c,
                              webm::Action* a) override {
    cluster_ms = static_cast<std::int64_t>(c.timecode.value());
    ++clusters;
    *a = webm::Action::kRead;
    return webm::Status(webm::Status::kOkCompleted);
  }
  webm::Status OnSimpleBlockBegin(const webm::ElementMetadata&, const webm::SimpleBlock& b,
                                  webm::Action* a) override {
    blocks.push_back({b.track_number, cluster_ms + b.timecode, b.is_key_frame, {}});
    *a = webm::Action::kRead;
    return webm::Status(webm::Status::kOkCompleted);
  }
  webm::Status OnFrame(const webm::FrameMetadata&, webm::Reader* reader, std::uint64_t* left) override {
    std::vector<std::uint8_t>& d = blocks.back().data;
    const std::size_t at = d.size();
    d.resize(at + *left);
    std::uint64_t got = 0;
    const webm::Status s = reader->Read(*left, d.data() + at, &got);
    *left -= got;
    return s;
  }
};

Seen parse(const std::vector<std::uint8_t>& bytes) {
  Seen seen;
  webm::BufferReader reader(bytes);
  webm::WebmParser parser;
  const webm::Status s = parser.Feed(&seen, &reader);
  EXPECT_TRUE(s.completed_ok()) << "libwebm: status " << s.code;
  return seen;
}

std::vector<std::uint8_t> payload(std::size_t n, std::uint8_t v) { return std::vector<std::uint8_t>(n, v); }

TEST(Webm, VideoAndSoundReadBackAsWritten) {
  WebmTrack video;
  video.codec_id = "V_AV1";
  video.codec_private = {0x81, 0x04, 0x0C, 0x00};
  video.width = 256;
  video.height = 128;
  WebmTrack sound;
  sound.codec_id = "A_OPUS";
  sound.channels = 2;
  sound.codec_private = opus_head(2, 1272);
  sound.codec_delay_ns = 26500000;
  sound.seek_preroll_ns = 80000000;
  std::vector<WebmBlock> v, a;
  for (int k = 0; k < 60; ++k)  // 30 fps, a key every 15 frames
    v.push_back({static_cast<std::uint64_t>(k) * 1000000000 / 30, k % 15 == 0,
                 payload(static_cast<std::size_t>(100 + k), static_cast<std::uint8_t>(k))});
  for (int k = 0; k < 101; ++k)  // 20 ms packets
    a.push_back({static_cast<std::uint64_t>(k) * 20000000, true,
                 payload(40, static_cast<std::uint8_t>(200 + k % 50))});
  const Seen s = parse(webm_bytes(video, v, sound, a, 2.0));
  EXPECT_EQ(s.doc_type, "webm");
  EXPECT_EQ(s.scale, 1e6);
  EXPECT_DOUBLE_EQ(s.duration_ms, 2000.0);
  ASSERT_EQ(s.tracks.size(), 2u);
  const webm::TrackEntry& t1 = s.tracks.at(1);
  EXPECT_EQ(t1.codec_id.value(), "V_AV1");
  EXPECT_EQ(t1.codec_private.value(), video.codec_private);
  EXPECT_EQ(t1.video.value().pixel_width.value(), 256u);
  EXPECT_EQ(t1.video.value().pixel_height.value(), 128u);
  const webm::TrackEntry& t2 = s.tracks.at(2);
  EXPECT_EQ(t2.codec_id.value(), "A_OPUS");
  EXPECT_EQ(t2.codec_delay.value(), 26500000u);
  EXPECT_EQ(t2.seek_pre_roll.value(), 80000000u);
  EXPECT_EQ(t2.audio.value().channels.value(), 2u);
  EXPECT_DOUBLE_EQ(t2.audio.value().sampling_frequency.value(), 48000.0);
  const std::vector<std::uint8_t>& head = t2.codec_private.value();
  ASSERT_EQ(head.size(), 19u);
  EXPECT_EQ(std::string(head.begin(), head.begin() + 8), "OpusHead");
  EXPECT_EQ(head[9], 2);
  EXPECT_EQ(head[10] | (head[11] << 8), 1272);
  // Every block, in its track, at its time (ms) and with its key flag and bytes.
  ASSERT_EQ(s.blocks.size(), v.size() + a.size());
  std::size_t vi = 0, ai = 0;
  std::int64_t last = -1;
  for (const Seen::Block& b : s.blocks) {
    EXPECT_GE(b.ms, last);
    last = b.ms;
    const WebmBlock& w = b.track == 1 ? v[vi++] : a[ai++];
    EXPECT_EQ(b.ms, static_cast<std::int64_t>(w.time_ns / 1000000));
    EXPECT_EQ(b.key, w.key);
    EXPECT_EQ(b.data, w.data);
  }
  EXPECT_EQ(s.clusters, 4);  // one per video key frame
}

TEST(Webm, SoundAloneAndBadBlocks) {
  WebmTrack sound;
  sound.codec_id = "A_OPUS";
  sound.channels = 1;
  sound.codec_private = opus_head(1, 312);
  std::vector<WebmBlock> a;
  for (int k = 0; k < 2000; ++k)
    a.push_back({static_cast<std::uint64_t>(k) * 20000000, true, payload(10, 1)});
  const Seen s = parse(webm_bytes(std::nullopt, {}, sound, a, 40.0));
  ASSERT_EQ(s.tracks.size(), 1u);
  EXPECT_EQ(s.blocks.size(), a.size());
  EXPECT_EQ(s.clusters, 2);  // 40 s of sound: a cluster at most every 30 s
  std::swap(a[3], a[4]);
  EXPECT_THROW(webm_bytes(std::nullopt, {}, sound, a, 40.0), Error);
  WebmTrack video;
  video.codec_id = "V_VP9";
  EXPECT_THROW(webm_bytes(video, {{0, false, payload(3, 0)}}, std::nullopt, {}, 1.0), Error);
}

}  // namespace
}  // namespace tempomesh
