// Rate-distortion and decoding speed of the .tmv stream against Draco per
// frame, both measured in one run on the same input frames:
//
//   codec_vs_draco INPUT [--frames N] [--every K] [--samples S]
//                  [--tolerances t1,t2,...] [--ratios r1,...]
//                  [--key-intervals k1,...] [--subdivide L] [--draco 0|1]
//                  [--repeats R] [--json FILE]
//
// Draco: every frame encoded on its own (qp 8..11, UVs qt 12, cl 7; and
// geometry only), decoded in process (timed: the fastest of R runs per
// frame). tempomesh: the sequence tracked once per (remeshing ratio, key
// interval) and written at every tolerance (a share of the first frame's
// diagonal), each stream decoded (timed: the fastest of R whole runs).
// Quality: D1 PSNR (peak = the input frame's bounding-box diagonal) of every
// K-th decoded frame against its input frame, S surface samples per mesh.
// Prints one row per configuration and the byte
// ratio at equal PSNR (docs/BENCHMARKS.md).
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/subdivide.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/track/track.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

using namespace tempomesh;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::unique_ptr<draco::Mesh> to_draco(const Mesh& m, bool uvs) {
  draco::TriangleSoupMeshBuilder b;
  b.Start(static_cast<int>(m.faces.size()));
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int tex = uvs ? b.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32) : -1;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    float p[3][3], t[3][2];
    for (int c = 0; c < 3; ++c) {
      const Vec3& x = m.positions[m.faces[f][static_cast<std::size_t>(c)]];
      for (int a = 0; a < 3; ++a) p[c][a] = static_cast<float>(x[a]);
      if (uvs) {
        const Vec2& u = m.uvs[m.uv_faces[f][static_cast<std::size_t>(c)]];
        t[c][0] = static_cast<float>(u.x());
        t[c][1] = static_cast<float>(u.y());
      }
    }
    const draco::FaceIndex fi(static_cast<std::uint32_t>(f));
    b.SetAttributeValuesForFace(pos, fi, p[0], p[1], p[2]);
    if (uvs) b.SetAttributeValuesForFace(tex, fi, t[0], t[1], t[2]);
  }
  return b.Finalize();
}

/// Draco mesh back to positions and faces (what D1 needs).
Mesh from_draco(const draco::Mesh& dm) {
  Mesh m;
  const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  m.positions.resize(pos->size());
  for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(pos->size()); ++i) {
    float v[3];
    pos->GetValue(i, v);
    m.positions[i.value()] = Vec3(v[0], v[1], v[2]);
  }
  m.faces.reserve(dm.num_faces());
  for (draco::FaceIndex f(0); f < dm.num_faces(); ++f) {
    const auto& face = dm.face(f);
    Tri t{};
    for (int c = 0; c < 3; ++c) t[static_cast<std::size_t>(c)] = pos->mapped_index(face[c]).value();
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) m.faces.push_back(t);
  }
  return m;
}

struct Row {
  std::string name;
  bool ours = false, uvs = true;
  double param = 0.0;           // qp or tolerance
  double bytes = 0.0;           // total
  double decode_seconds = 0.0;  // total
  double inter_decode_seconds = 0.0;
  std::size_t frames = 0, inter_frames = 0, key_frames = 0;
  double psnr_sum = 0.0, psnr_min = 1e300;
  std::size_t psnr_count = 0;
  [[nodiscard]] double psnr() const { return psnr_count ? psnr_sum / static_cast<double>(psnr_count) : 0.0; }
  [[nodiscard]] double per_frame() const { return frames ? bytes / static_cast<double>(frames) : 0.0; }
};

double d1(const Mesh& ref, const Mesh& test, std::size_t samples) {
  SamplingOptions o;
  o.count = samples;
  return point_cloud_psnr(ref, test, o).first.psnr;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: codec_vs_draco INPUT [--frames N] [--every K] [--samples S] [--tolerances a,b,..] "
                 "[--ratios a,..]\n"
                 "                      [--key-intervals k,..] [--subdivide L] [--draco 0|1] [--repeats R] "
                 "[--json FILE]\n");
    return 2;
  }
  std::string input = argv[1], json_path;
  std::size_t max_frames = 1u << 30, every = 5, samples = 1000000;
  int subdivide = 0, repeats = 3;
  bool with_draco = true;
  std::vector<double> tolerances = {1.0e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3};
  std::vector<double> ratios = {0.5};
  std::vector<double> intervals = {static_cast<double>(TrackOptions{}.key_interval)};
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--frames")
      max_frames = std::stoul(v);
    else if (k == "--every")
      every = std::max<std::size_t>(1, std::stoul(v));
    else if (k == "--samples")
      samples = std::stoul(v);
    else if (k == "--subdivide")
      subdivide = std::stoi(v);
    else if (k == "--json")
      json_path = v;
    else if (k == "--draco")
      with_draco = v != "0";
    else if (k == "--repeats")
      repeats = std::max(1, std::stoi(v));
    else if (k == "--tolerances" || k == "--ratios" || k == "--key-intervals") {
      std::vector<double>& list = k == "--ratios" ? ratios : k == "--tolerances" ? tolerances : intervals;
      list.clear();
      std::size_t p = 0;
      while (p < v.size()) {
        const std::size_t q = v.find(',', p);
        list.push_back(std::stod(v.substr(p, q == std::string::npos ? std::string::npos : q - p)));
        if (q == std::string::npos) break;
        p = q + 1;
      }
    }
  }
  std::filesystem::path data = input;
  if (!std::filesystem::exists(
          data.has_filename() && data.string().find('%') != std::string::npos ? data.parent_path() : data)) {
    std::printf("SKIP: %s not found (the shared data sets live in ../shared/data)\n", input.c_str());
    return 0;
  }
  const Sequence seq = Sequence::open(input);
  const std::size_t n = std::min(max_frames, seq.size());
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / fmt::format("codec_vs_draco_{}", getpid());
  std::filesystem::create_directories(tmp);

  // Draco per frame.
  std::vector<Row> draco_rows;
  for (bool uvs : {true, false})
    for (int qp = 8; qp <= 11 && with_draco; ++qp) {
      Row r;
      r.name = fmt::format("draco qp {}{}", qp, uvs ? " qt 12" : " (geometry only)");
      r.uvs = uvs;
      r.param = qp;
      draco_rows.push_back(r);
    }
  // Ours: one run (read -> remesh -> track) per (remeshing ratio, key interval), its groups
  // written at every tolerance (a stream sink each, pipeline/encode.h). The interval is named
  // only when several are compared. (A run over the first N frames of a longer input is a
  // chunk of it: its streams carry a 32-byte chunk record.)
  const Sequence ours = n < seq.size() ? seq.select(FrameRange{0, n - 1, 1}) : seq;
  const double diagonal = bounding_box(seq.load(0)).diagonal();
  std::vector<std::string> writer_file;
  std::vector<Row> our_rows;
  double track_seconds = 0.0;
  for (double ratio : ratios)
    for (double interval : intervals) {
      PipelineOptions o;
      o.track.remesh.target_ratio = ratio;
      o.track.key_interval = static_cast<int>(interval);
      const bool named = intervals.size() > 1;
      const std::string file =
          named ? fmt::format("{}_k{}", ratio, o.track.key_interval) : fmt::format("{}", ratio);
      const std::string label =
          named ? fmt::format("{} keys every {}", ratio, o.track.key_interval) : fmt::format("{}", ratio);
      std::vector<std::unique_ptr<StreamSink>> streams;
      std::vector<GroupSink*> sinks;
      for (double t : tolerances) {
        o.tolerance_share = t;
        writer_file.push_back(fmt::format("r{}_t{}.tmv", file, t));
        streams.push_back(std::make_unique<StreamSink>(tmp / writer_file.back(), o));
        sinks.push_back(streams.back().get());
        Row r;
        r.ours = true;
        r.param = t;
        r.name = fmt::format("tempomesh ratio {} tolerance {:.2g} diag ({:.3g})", label, t, t * diagonal);
        our_rows.push_back(r);
      }
      track_seconds += run_pipeline(ours, o, sinks, {[&](std::size_t done) {
                                      std::fprintf(stderr, "\rtracking: frame %zu/%zu", done, n);
                                    }})
                           .seconds;
      std::fprintf(stderr, "\n");
    }
  for (std::size_t i = 0; i < n && with_draco; ++i) {
    const Mesh frame = seq.load(i);
    const bool measure = i % every == 0;
    for (Row& r : draco_rows) {
      const bool uvs = r.uvs && frame.has_uvs();
      const auto dm = to_draco(frame, uvs);
      draco::Encoder enc;
      enc.SetSpeedOptions(3, 3);  // cl 7
      enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, static_cast<int>(r.param));
      if (uvs) enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 12);
      draco::EncoderBuffer buf;
      if (!enc.EncodeMeshToBuffer(*dm, &buf).ok()) {
        std::fprintf(stderr, "draco failed on frame %zu\n", i);
        return 1;
      }
      r.bytes += static_cast<double>(buf.size());
      ++r.frames;
      // Decoding: the fastest of `repeats` runs (as for ours below).
      std::unique_ptr<draco::Mesh> decoded;
      double fastest = 1e300;
      for (int rep = 0; rep < repeats; ++rep) {
        const auto t0 = Clock::now();
        draco::DecoderBuffer in;
        in.Init(buf.data(), buf.size());
        draco::Decoder dec;
        auto result = dec.DecodeMeshFromBuffer(&in);
        fastest = std::min(fastest, seconds_since(t0));
        if (!result.ok()) return 1;
        decoded = std::move(result).value();
      }
      r.decode_seconds += fastest;
      if (measure) {
        const double p = d1(frame, from_draco(*decoded), samples);
        r.psnr_sum += p;
        r.psnr_min = std::min(r.psnr_min, p);
        ++r.psnr_count;
      }
    }
    std::fprintf(stderr, "\rdraco: frame %zu/%zu", i + 1, n);
  }
  std::fprintf(stderr, "\n");
  for (std::size_t k = 0; k < our_rows.size(); ++k) {
    Row& r = our_rows[k];
    const std::filesystem::path path = tmp / writer_file[k];
    r.bytes = static_cast<double>(std::filesystem::file_size(path));
    // Decode speed: the whole stream, nothing else timed; the fastest of
    // `repeats` runs. "Inter": frames that follow an inter frame (the first
    // after a key also sets up the segment's inter coder).
    const StreamReader reader = StreamReader::open(path);
    std::vector<bool> is_key(reader.info().frames + 1, false);
    for (const SegmentInfo& s : reader.segments())
      if (s.first_frame < is_key.size()) is_key[s.first_frame] = true;
    std::size_t last_frame = 0;
    r.decode_seconds = 1e300;
    for (int rep = 0; rep < repeats; ++rep) {
      double inter_seconds = 0.0;
      std::size_t inter_frames = 0;
      auto t_prev = Clock::now();
      bool in_key = true;
      const auto t0 = Clock::now();
      reader.decode([&](std::size_t f, const Mesh&) {
        const double dt = seconds_since(t_prev);
        const bool key = f < is_key.size() && is_key[f];
        if (!key && !in_key) {
          inter_seconds += dt;
          ++inter_frames;
        }
        in_key = key;
        last_frame = f;
        t_prev = Clock::now();
      });
      const double total = seconds_since(t0);
      if (total < r.decode_seconds) {
        r.decode_seconds = total;
        r.inter_decode_seconds = inter_seconds;
        r.inter_frames = inter_frames;
      }
    }
    r.frames = last_frame + 1;
    r.key_frames = reader.segments().size();
    r.name += fmt::format(", {} key frames", r.key_frames);
    // Quality against the input frames.
    reader.decode([&](std::size_t f, const Mesh& m) {
      if (f % every != 0) return;
      const double p = d1(seq.load(f), subdivide_butterfly(m, subdivide), samples);
      r.psnr_sum += p;
      r.psnr_min = std::min(r.psnr_min, p);
      ++r.psnr_count;
    });
  }
  std::filesystem::remove_all(tmp);

  std::printf(
      "%s: %zu frames, D1 PSNR over every %zu-th frame (%zu samples per mesh%s), tracking and coding %.2f s "
      "per frame "
      "(all ratios)\n\n",
      input.c_str(), n, every, samples,
      subdivide ? fmt::format("; ours after {} level(s) of butterfly subdivision", subdivide).c_str() : "",
      track_seconds / static_cast<double>(n));
  std::printf(
      "| configuration | bytes per frame | D1 PSNR mean (min) | decode ms per frame |\n|---|---|---|---|\n");
  nlohmann::json rows = nlohmann::json::array();
  for (const auto* set : {&draco_rows, &our_rows})
    for (const Row& r : *set) {
      const double ms = 1e3 * r.decode_seconds / static_cast<double>(std::max<std::size_t>(1, r.frames));
      std::printf("| %s | %.0f | %.2f (%.2f) | %.3f%s |\n", r.name.c_str(), r.per_frame(), r.psnr(),
                  r.psnr_min, ms,
                  r.ours ? fmt::format(" (inter {:.3f})",
                                       1e3 * r.inter_decode_seconds /
                                           static_cast<double>(std::max<std::size_t>(1, r.inter_frames)))
                               .c_str()
                         : "");
      rows.push_back({{"name", r.name},
                      {"bytes_per_frame", r.per_frame()},
                      {"psnr", r.psnr()},
                      {"psnr_min", r.psnr_min},
                      {"decode_ms", ms},
                      {"ours", r.ours},
                      {"uvs", r.uvs},
                      {"key_frames", r.key_frames}});
    }
  std::printf(
      "\n| Draco point | Draco bytes/frame | ours at that PSNR (configuration) | ratio | decode speed-up "
      "(that configuration) |\n|---|---|---|---|---|\n");
  for (const Row& d : draco_rows) {
    if (!d.uvs) continue;
    const Row* best = nullptr;
    for (const Row& r : our_rows)
      if (r.psnr() >= d.psnr() && (!best || r.per_frame() < best->per_frame())) best = &r;
    const double dms = 1e3 * d.decode_seconds / static_cast<double>(d.frames);
    if (!best) {
      std::printf("| %s (%.2f dB) | %.0f | not reached | - | - |\n", d.name.c_str(), d.psnr(), d.per_frame());
      continue;
    }
    const double ms =
        1e3 * best->decode_seconds / static_cast<double>(std::max<std::size_t>(1, best->frames));
    std::printf("| %s (%.2f dB) | %.0f | %.0f (%s) | 1/%.1f | %.1fx |\n", d.name.c_str(), d.psnr(),
                d.per_frame(), best->per_frame(), best->name.c_str(), d.per_frame() / best->per_frame(),
                dms / ms);
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << nlohmann::json{
        {"input", input},
        {"frames", n},
        {"every", every},
        {"samples", samples},
        {"rows", rows}}.dump(2);
  }
  return 0;
}
