#include "tempomesh/io/webm.h"

#include "tempomesh/core/error.h"

#include <algorithm>
#include <cstring>

namespace tempomesh {
namespace {

// EBML and Matroska element ids (RFC 8794, RFC 9559), as their bytes are written.
constexpr std::uint32_t kEbml = 0x1A45DFA3, kEbmlVersion = 0x4286, kEbmlReadVersion = 0x42F7,
                        kEbmlMaxIdLength = 0x42F2, kEbmlMaxSizeLength = 0x42F3, kDocType = 0x4282,
                        kDocTypeVersion = 0x4287, kDocTypeReadVersion = 0x4285;
constexpr std::uint32_t kSegment = 0x18538067, kInfo = 0x1549A966, kTimestampScale = 0x2AD7B1,
                        kDuration = 0x4489, kMuxingApp = 0x4D80, kWritingApp = 0x5741;
constexpr std::uint32_t kTracks = 0x1654AE6B, kTrackEntry = 0xAE, kTrackNumber = 0xD7, kTrackUid = 0x73C5,
                        kTrackType = 0x83, kCodecId = 0x86, kCodecPrivate = 0x63A2, kCodecDelay = 0x56AA,
                        kSeekPreRoll = 0x56BB, kVideo = 0xE0, kPixelWidth = 0xB0, kPixelHeight = 0xBA,
                        kAudio = 0xE1, kSamplingFrequency = 0xB5, kChannels = 0x9F, kFlagLacing = 0x9C;
constexpr std::uint32_t kCluster = 0x1F43B675, kClusterTimestamp = 0xE7, kSimpleBlock = 0xA3;

/// Nanoseconds per timestamp unit (1 ms).
constexpr std::uint64_t kScale = 1000000;

void put_id(std::vector<std::uint8_t>& out, std::uint32_t id) {
  int n = id > 0xFFFFFF ? 4 : id > 0xFFFF ? 3 : id > 0xFF ? 2 : 1;
  while (n-- > 0) out.push_back(static_cast<std::uint8_t>(id >> (8 * n)));
}

/// An element's size as an 8-byte EBML variable-size integer.
void put_size(std::vector<std::uint8_t>& out, std::uint64_t size) {
  out.push_back(0x01);
  for (int i = 6; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(size >> (8 * i)));
}

void element(std::vector<std::uint8_t>& out, std::uint32_t id, const std::vector<std::uint8_t>& payload) {
  put_id(out, id);
  put_size(out, payload.size());
  out.insert(out.end(), payload.begin(), payload.end());
}

void uint_element(std::vector<std::uint8_t>& out, std::uint32_t id, std::uint64_t v) {
  std::vector<std::uint8_t> p;
  int n = 1;
  while (n < 8 && (v >> (8 * n)) != 0) ++n;
  while (n-- > 0) p.push_back(static_cast<std::uint8_t>(v >> (8 * n)));
  element(out, id, p);
}

void float_element(std::vector<std::uint8_t>& out, std::uint32_t id, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, 8);
  std::vector<std::uint8_t> p;
  for (int i = 7; i >= 0; --i) p.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  element(out, id, p);
}

void string_element(std::vector<std::uint8_t>& out, std::uint32_t id, const std::string& s) {
  element(out, id, std::vector<std::uint8_t>(s.begin(), s.end()));
}

std::vector<std::uint8_t> track_entry(const WebmTrack& t, std::uint64_t number) {
  std::vector<std::uint8_t> e;
  const bool video = t.codec_id.rfind("V_", 0) == 0;
  uint_element(e, kTrackNumber, number);
  uint_element(e, kTrackUid, number);
  uint_element(e, kTrackType, video ? 1 : 2);
  uint_element(e, kFlagLacing, 0);
  string_element(e, kCodecId, t.codec_id);
  if (!t.codec_private.empty()) element(e, kCodecPrivate, t.codec_private);
  if (video) {
    std::vector<std::uint8_t> v;
    uint_element(v, kPixelWidth, static_cast<std::uint64_t>(t.width));
    uint_element(v, kPixelHeight, static_cast<std::uint64_t>(t.height));
    element(e, kVideo, v);
  } else {
    uint_element(e, kCodecDelay, t.codec_delay_ns);
    uint_element(e, kSeekPreRoll, t.seek_preroll_ns);
    std::vector<std::uint8_t> a;
    float_element(a, kSamplingFrequency, 48000.0);
    uint_element(a, kChannels, static_cast<std::uint64_t>(t.channels));
    element(e, kAudio, a);
  }
  return e;
}

struct Pending {
  std::uint64_t track;
  const WebmBlock* block;
};

}  // namespace

std::vector<std::uint8_t> opus_head(int channels, std::uint16_t pre_skip) {
  std::vector<std::uint8_t> h = {'O', 'p', 'u', 's', 'H',
                                 'e', 'a', 'd', 1,   static_cast<std::uint8_t>(channels)};
  h.push_back(static_cast<std::uint8_t>(pre_skip & 0xFF));
  h.push_back(static_cast<std::uint8_t>(pre_skip >> 8));
  for (std::uint32_t rate = 48000, i = 0; i < 4; ++i) h.push_back(static_cast<std::uint8_t>(rate >> (8 * i)));
  h.push_back(0);  // output gain
  h.push_back(0);
  h.push_back(0);  // channel mapping family 0 (mono or stereo)
  return h;
}

std::vector<std::uint8_t> webm_bytes(const std::optional<WebmTrack>& video,
                                     const std::vector<WebmBlock>& video_blocks,
                                     const std::optional<WebmTrack>& sound,
                                     const std::vector<WebmBlock>& sound_blocks, double duration_s) {
  const auto ordered = [](const std::vector<WebmBlock>& b) {
    return std::is_sorted(b.begin(), b.end(),
                          [](const WebmBlock& x, const WebmBlock& y) { return x.time_ns < y.time_ns; });
  };
  if (!ordered(video_blocks) || !ordered(sound_blocks)) throw Error("webm: blocks out of time order");
  if (video && !video_blocks.empty() && !video_blocks.front().key)
    throw Error("webm: the first video block is not a key frame");
  std::vector<std::uint8_t> out;
  std::vector<std::uint8_t> header;
  uint_element(header, kEbmlVersion, 1);
  uint_element(header, kEbmlReadVersion, 1);
  uint_element(header, kEbmlMaxIdLength, 4);
  uint_element(header, kEbmlMaxSizeLength, 8);
  string_element(header, kDocType, "webm");
  uint_element(header, kDocTypeVersion, 4);
  uint_element(header, kDocTypeReadVersion, 2);
  element(out, kEbml, header);

  std::vector<std::uint8_t> segment, info, tracks;
  uint_element(info, kTimestampScale, kScale);
  float_element(info, kDuration, duration_s * 1e9 / static_cast<double>(kScale));
  string_element(info, kMuxingApp, "tempomesh");
  string_element(info, kWritingApp, "tempomesh");
  element(segment, kInfo, info);
  const std::uint64_t video_track = video ? 1 : 0, sound_track = sound ? (video ? 2 : 1) : 0;
  if (video) element(tracks, kTrackEntry, track_entry(*video, video_track));
  if (sound) element(tracks, kTrackEntry, track_entry(*sound, sound_track));
  element(segment, kTracks, tracks);

  // Every block in time order (video before sound at a tie); a cluster at each video key frame.
  std::vector<Pending> all;
  if (video)
    for (const WebmBlock& b : video_blocks) all.push_back({video_track, &b});
  if (sound)
    for (const WebmBlock& b : sound_blocks) all.push_back({sound_track, &b});
  std::stable_sort(all.begin(), all.end(),
                   [](const Pending& a, const Pending& b) { return a.block->time_ns < b.block->time_ns; });
  std::vector<std::uint8_t> cluster;
  std::uint64_t cluster_ms = 0;
  bool open = false;
  const auto close = [&] {
    if (open) element(segment, kCluster, cluster);
    cluster.clear();
    open = false;
  };
  for (const Pending& p : all) {
    const std::uint64_t ms = p.block->time_ns / kScale;
    const bool video_key = p.track == video_track && p.block->key;
    if (!open || video_key || ms - cluster_ms > 30000) {
      close();
      cluster_ms = ms;
      uint_element(cluster, kClusterTimestamp, cluster_ms);
      open = true;
    }
    std::vector<std::uint8_t> block;
    block.push_back(static_cast<std::uint8_t>(0x80 | p.track));  // the track number, a 1-byte vint
    const auto relative = static_cast<std::int16_t>(ms - cluster_ms);
    block.push_back(static_cast<std::uint8_t>(static_cast<std::uint16_t>(relative) >> 8));
    block.push_back(static_cast<std::uint8_t>(relative & 0xFF));
    block.push_back(p.block->key ? 0x80 : 0x00);
    block.insert(block.end(), p.block->data.begin(), p.block->data.end());
    element(cluster, kSimpleBlock, block);
  }
  close();
  element(out, kSegment, segment);
  return out;
}

}  // namespace tempomesh
