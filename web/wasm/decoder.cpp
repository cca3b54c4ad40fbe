// The stream decoder for the browser: the codec's own decoder sources
// (src/tempomesh/codec, the files CMake lists as codec_decoder_sources),
// compiled by emscripten, behind a small C interface that a Web Worker calls.
// One segment (a key-frame group) is decoded at a time into buffers the worker
// copies out as transferable typed arrays:
//   - the grid positions of every frame (integers: what every decoder of the
//     format reproduces bit for bit, compared with the native decoder's in
//     the tests),
//   - positions as float32 for rendering, per render vertex (a decoded vertex
//     split where its faces give it different UVs, as a GPU needs),
//   - the render vertices' UVs and the faces' indices into them.
// Errors never escape: a call that fails returns a null or negative result and
// tm_error() says why (the DecodeError's one line, naming the segment).
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/seams.h"

#ifdef __EMSCRIPTEN__
#include <emscripten/emscripten.h>
#else
#define EMSCRIPTEN_KEEPALIVE  // a native build of the same interface (bench/decode_speed)
#endif

#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace {

std::string g_error;

struct Decoder {
  explicit Decoder(tempomesh::StreamReader r) : reader(std::move(r)) {}
  tempomesh::StreamReader reader;
  // The segment decoded last.
  std::uint32_t frames = 0, vertices = 0, render_vertices = 0, faces = 0;
  std::vector<std::int32_t> grid;        // frames x vertices x 3
  std::vector<float> positions;          // frames x render_vertices x 3
  std::vector<float> uvs;                // render_vertices x 2
  std::vector<std::uint32_t> indices;    // faces x 3, into the render vertices
  std::vector<std::uint32_t> vertex_of;  // render vertex -> decoded vertex
};

/// Runs `f`, turning an exception into `g_error` and `fail`.
template <class F, class R>
R guarded(F&& f, R fail) {
  try {
    g_error.clear();
    return f();
  } catch (const std::exception& e) {
    g_error = e.what();
  } catch (...) {
    g_error = "unknown error";
  }
  return fail;
}

/// The render vertices of a key: one per distinct (vertex, UV) pair of its faces' corners, as
/// the glTF export splits them (core/seams.h).
void split_by_uv(const tempomesh::codec::QuantizedKey& key, Decoder& d) {
  tempomesh::SeamSplit s = tempomesh::split_uv_seams(key.faces, key.uv_faces);
  d.indices = std::move(s.indices);
  d.vertex_of = std::move(s.position);
  d.uvs.clear();
  if (!key.uv_faces.empty())
    for (const std::uint32_t t : s.uv) {
      const tempomesh::Vec2 uv = key.uv_grid.point(key.uvs[t]);
      d.uvs.push_back(static_cast<float>(uv.x()));
      d.uvs.push_back(static_cast<float>(uv.y()));
    }
  d.render_vertices = static_cast<std::uint32_t>(d.vertex_of.size());
}

}  // namespace

extern "C" {

/// The last failure's message ("" after a call that succeeded).
EMSCRIPTEN_KEEPALIVE const char* tm_error() { return g_error.c_str(); }

/// A decoder of the stream in `data` (copied); null on a bad stream (tm_error says why).
EMSCRIPTEN_KEEPALIVE Decoder* tm_open(const std::uint8_t* data, std::uint32_t size) {
  return guarded(
      [&]() -> Decoder* {
        return new Decoder(
            tempomesh::StreamReader::from_memory(std::vector<std::uint8_t>(data, data + size), "stream"));
      },
      static_cast<Decoder*>(nullptr));
}

EMSCRIPTEN_KEEPALIVE void tm_close(Decoder* d) { delete d; }

/// The stream's header into `out` (13 doubles): frames, segments, fps, tolerance, bbox min
/// (3), bbox max (3), has UVs, texture codec (0 none, 1 AV1, 2 VP9), texture width.
EMSCRIPTEN_KEEPALIVE void tm_info(const Decoder* d, double* out) {
  const tempomesh::StreamInfo& i = d->reader.info();
  const double v[13] = {static_cast<double>(i.frames),
                        static_cast<double>(i.segments),
                        i.fps,
                        i.tolerance,
                        i.bbox_min.x(),
                        i.bbox_min.y(),
                        i.bbox_min.z(),
                        i.bbox_max.x(),
                        i.bbox_max.y(),
                        i.bbox_max.z(),
                        i.has_uvs ? 1.0 : 0.0,
                        static_cast<double>(i.texture.codec),
                        static_cast<double>(i.texture.width)};
  std::memcpy(out, v, sizeof v);
}

/// Segment `s` into `out` (4 numbers): first frame, frames, key vertices, key faces; -1 when
/// there is no such segment.
EMSCRIPTEN_KEEPALIVE int tm_segment_info(const Decoder* d, std::uint32_t s, std::uint32_t* out) {
  if (s >= d->reader.segments().size()) return -1;
  const tempomesh::SegmentInfo& i = d->reader.segments()[s];
  out[0] = i.first_frame;
  out[1] = i.frames;
  out[2] = i.vertices;
  out[3] = i.faces;
  return 0;
}

/// Decodes segment `s` into the decoder's buffers; 0, or -1 (tm_error names the segment).
EMSCRIPTEN_KEEPALIVE int tm_decode_segment(Decoder* d, std::uint32_t s) {
  return guarded(
      [&]() -> int {
        if (s >= d->reader.segments().size()) throw tempomesh::Error("no segment " + std::to_string(s));
        d->frames = 0;
        d->grid.clear();
        d->positions.clear();
        d->reader.decode_segment_grid(s, [&](std::size_t, const tempomesh::codec::QuantizedKey& key,
                                             const std::vector<tempomesh::codec::IVec3>& q) {
          if (d->frames == 0) {
            split_by_uv(key, *d);
            d->vertices = static_cast<std::uint32_t>(key.positions.size());
            d->faces = static_cast<std::uint32_t>(key.faces.size());
            const std::size_t n = d->reader.segments()[s].frames;
            d->grid.reserve(n * d->vertices * 3);
            d->positions.reserve(n * d->render_vertices * 3);
          }
          for (const auto& p : q) d->grid.insert(d->grid.end(), p.begin(), p.end());
          for (const std::uint32_t v : d->vertex_of) {
            const tempomesh::Vec3 x = key.grid.point(q[v]);
            d->positions.push_back(static_cast<float>(x.x()));
            d->positions.push_back(static_cast<float>(x.y()));
            d->positions.push_back(static_cast<float>(x.z()));
          }
          ++d->frames;
        });
        return 0;
      },
      -1);
}

/// The decoded segment's counts into `out` (4 numbers): frames, vertices, render vertices, faces.
EMSCRIPTEN_KEEPALIVE void tm_counts(const Decoder* d, std::uint32_t* out) {
  out[0] = d->frames;
  out[1] = d->vertices;
  out[2] = d->render_vertices;
  out[3] = d->faces;
}

/// A group's texture block (docs/FORMAT.md; a package's .tmt file) of `frames` frames into `out`
/// (3 + 2 x frames numbers): codec id, width, height, then per frame its packet's offset in the
/// block and size; 0, or -1 on damage (tm_error says why). The block's layout is the codec's own
/// (`texture_block_layout`): the player keeps no copy of it.
EMSCRIPTEN_KEEPALIVE int tm_texture_block(const std::uint8_t* data, std::uint32_t size, std::uint32_t frames,
                                          std::uint32_t* out) {
  return guarded(
      [&]() -> int {
        const tempomesh::TextureBlockLayout t =
            tempomesh::texture_block_layout(data, size, 0, frames, "texture block");
        out[0] = t.codec;
        out[1] = static_cast<std::uint32_t>(t.width);
        out[2] = static_cast<std::uint32_t>(t.height);
        for (std::size_t k = 0; k < t.packets.size(); ++k) {
          out[3 + 2 * k] = static_cast<std::uint32_t>(t.packets[k].first);
          out[4 + 2 * k] = static_cast<std::uint32_t>(t.packets[k].second);
        }
        return 0;
      },
      -1);
}

/// Numbers before a sound block's packets in `tm_sound_block`'s answer.
constexpr std::uint32_t kSoundHead = 10;

/// A group's sound block (docs/FORMAT.md, "Sound block"; a package's .tma file) into `out`, which
/// holds `capacity` numbers: codec id, channels, rate, first sample (low and high 32 bits),
/// samples, skip, first frame, frames, packet count N, then per packet its offset in the block
/// and size (kSoundHead + 2 N numbers; N is at most size / 3). Returns N, or -1 on damage or a
/// short `out` (tm_error says why). The layout is the codec's own (`sound_block_layout`).
EMSCRIPTEN_KEEPALIVE int tm_sound_block(const std::uint8_t* data, std::uint32_t size, std::uint32_t* out,
                                        std::uint32_t capacity) {
  return guarded(
      [&]() -> int {
        const tempomesh::SoundBlockLayout b = tempomesh::sound_block_layout(data, size, "sound block");
        if (capacity < kSoundHead + 2 * b.packets.size())
          throw tempomesh::Error("sound block: too many packets");
        const tempomesh::SegmentSound& s = b.sound;
        const std::uint32_t head[kSoundHead] = {s.codec,
                                                static_cast<std::uint32_t>(s.channels),
                                                static_cast<std::uint32_t>(s.rate),
                                                static_cast<std::uint32_t>(s.first_sample & 0xFFFFFFFFu),
                                                static_cast<std::uint32_t>(s.first_sample >> 32),
                                                s.samples,
                                                s.skip,
                                                b.header.first_frame,
                                                b.header.frames,
                                                static_cast<std::uint32_t>(b.packets.size())};
        std::copy(head, head + kSoundHead, out);
        for (std::size_t k = 0; k < b.packets.size(); ++k) {
          out[kSoundHead + 2 * k] = static_cast<std::uint32_t>(b.packets[k].first);
          out[kSoundHead + 2 * k + 1] = static_cast<std::uint32_t>(b.packets[k].second);
        }
        return static_cast<int>(b.packets.size());
      },
      -1);
}

/// The name of texture codec `id` ("av1", "vp9"; "" for another): the format's table, for the
/// player's checks and the tests that hold the JavaScript side to it.
EMSCRIPTEN_KEEPALIVE const char* tm_texture_codec_name(std::uint32_t id) {
  return tempomesh::texture_codec_name(id).data();
}

EMSCRIPTEN_KEEPALIVE const std::int32_t* tm_grid(const Decoder* d) { return d->grid.data(); }
EMSCRIPTEN_KEEPALIVE const float* tm_positions(const Decoder* d) { return d->positions.data(); }
EMSCRIPTEN_KEEPALIVE const float* tm_uvs(const Decoder* d) { return d->uvs.data(); }
EMSCRIPTEN_KEEPALIVE const std::uint32_t* tm_indices(const Decoder* d) { return d->indices.data(); }

}  // extern "C"
