// Joining packages of consecutive chunks of one input: the joined package's files
// are the chunks' byte for byte, its groups and rates run on, it decodes as the
// chunks do one by one; gaps, overlaps, disagreements and damage are refused
// with nothing written.
#include "tempomesh/package/package_concat.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/sha256.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/package/package_reader.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/sample/sample.h"

#include "support/shapes.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

/// A 9-frame textured sample and packages of it, made once for the suite: chunks of frames
/// 0-3, 4-8 and 5-8, 4-8 at another ladder, and the whole input.
class PackageConcat : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir = std::make_unique<test::TempDir>();
    SampleOptions so;
    so.frames = 9;
    so.target_faces = 3000;
    so.texture_size = 64;
    so.frame_textures = true;
    write_sample(dir->path() / "s", so);
    const Sequence seq = Sequence::open((dir->path() / "s/frames").string());
    PackageOptions po;
    po.run.track.key_interval = 3;
    po.run.track.key_topology = false;
    po.run.track.max_error = 1e9;
    po.run.track.max_error_share = 1.0;
    po.run.texture.enabled = true;
    po.ladder = {{1.0, 2.5e-4, 64, 200}, {0.5, 1e-3, 32, 60}};
    const auto package = [&](const char* name, std::size_t first, std::size_t last) {
      (void)package_sequence(seq.select({first, last, 1}), dir->path() / name, po);
    };
    package("a", 0, 3);
    package("b", 4, 8);
    package("c", 5, 8);
    (void)package_sequence(seq, dir->path() / "whole", po);
    po.ladder[1].texture_kbps = 80;
    package("b_other_ladder", 4, 8);
  }
  static void TearDownTestSuite() { dir.reset(); }

  static fs::path path(const char* name) { return dir->path() / name; }
  static nlohmann::json manifest(const fs::path& package) {
    return nlohmann::json::parse(test::read_text(package / "manifest.json"));
  }
  /// Every frame of `rendition` with its picture (RGB).
  static std::map<std::size_t, std::pair<Mesh, std::vector<std::uint8_t>>> decode(const fs::path& package,
                                                                                  std::size_t rendition) {
    std::map<std::size_t, std::pair<Mesh, std::vector<std::uint8_t>>> out;
    struct Frames : FrameWriter {
      std::map<std::size_t, std::pair<Mesh, std::vector<std::uint8_t>>>& out;
      explicit Frames(std::map<std::size_t, std::pair<Mesh, std::vector<std::uint8_t>>>& o) : out(o) {}
      void frame(std::size_t f, const Mesh& m, const Image* p) override {
        out[f] = {m, p ? p->rgb : std::vector<std::uint8_t>{}};
      }
    } frames(out);
    SourceOptions o;
    o.rendition = rendition;
    FrameSource r = FrameSource::open(package.string(), o);
    (void)r.read(0, r.info().frames - 1, frames);
    return out;
  }
  /// The message of the Error `f` throws (fails when it throws none).
  template <class F>
  static std::string error_of(F f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error";
    return {};
  }

  static inline std::unique_ptr<test::TempDir> dir;
};

TEST_F(PackageConcat, TheJoinedPackageIsTheChunksFilesRenumbered) {
  const fs::path out = path("joined");
  const PackageConcatResult result = concat_packages({path("a"), path("b")}, out);
  const nlohmann::json a = manifest(path("a")), b = manifest(path("b")), j = manifest(out);
  // The chunks took their defaults from the input's first frame: the same tolerances and
  // texture sizes as each other and as the whole input's package.
  const nlohmann::json whole = manifest(path("whole"));
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(b["renditions"][k]["tolerance"], a["renditions"][k]["tolerance"]);
    EXPECT_EQ(a["renditions"][k]["tolerance"], whole["renditions"][k]["tolerance"]);
    for (const char* field : {"codec", "webcodecs_codec", "width", "height"}) {
      EXPECT_EQ(b["renditions"][k]["texture"][field], a["renditions"][k]["texture"][field]);
      EXPECT_EQ(a["renditions"][k]["texture"][field], whole["renditions"][k]["texture"][field]);
    }
  }
  EXPECT_EQ(a["chunk"], (nlohmann::json{{"first_input_frame", 0}, {"step", 1}, {"input_frames", 9}}));
  EXPECT_EQ(b["chunk"]["first_input_frame"], 4);

  ASSERT_EQ(result.parts.size(), 2u);
  EXPECT_EQ(result.parts[1].first_frame, 4u);
  EXPECT_EQ(j["frames"], 9);
  EXPECT_EQ(j["generator"], "tempomesh concat");
  EXPECT_EQ(j["chunk"], (nlohmann::json{{"first_input_frame", 0}, {"step", 1}, {"input_frames", 9}}));
  const std::size_t ga = a["groups"].size(), gb = b["groups"].size();
  ASSERT_EQ(j["groups"].size(), ga + gb);
  EXPECT_EQ(result.files.size(), 2 * 2 * (ga + gb) + 1);
  for (std::size_t g = 0; g < ga + gb; ++g) {
    const nlohmann::json& from = g < ga ? a["groups"][g] : b["groups"][g - ga];
    const std::size_t offset = g < ga ? 0 : 4;
    EXPECT_EQ(j["groups"][g]["index"], g);
    EXPECT_EQ(j["groups"][g]["first_frame"], from["first_frame"].get<std::size_t>() + offset);
    EXPECT_DOUBLE_EQ(j["groups"][g]["start_s"].get<double>(),
                     static_cast<double>(from["first_frame"].get<std::size_t>() + offset) / 30.0);
    EXPECT_EQ(j["groups"][g]["bbox"], from["bbox"]);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(j["bbox"]["min"][i],
              std::min(a["bbox"]["min"][i].get<double>(), b["bbox"]["min"][i].get<double>()));
    EXPECT_EQ(j["bbox"]["max"][i],
              std::max(a["bbox"]["max"][i].get<double>(), b["bbox"]["max"][i].get<double>()));
  }
  for (std::size_t k = 0; k < 2; ++k) {
    const nlohmann::json& r = j["renditions"][k];
    EXPECT_EQ(r["ladder_step"], a["renditions"][k]["ladder_step"]);
    std::uint64_t bytes = 0, texture_bytes = 0;
    double key_vertices = 0.0, peak = 0.0;
    for (std::size_t g = 0; g < ga + gb; ++g) {
      const nlohmann::json& from =
          g < ga ? a["renditions"][k]["segments"][g] : b["renditions"][k]["segments"][g - ga];
      const nlohmann::json& to = r["segments"][g];
      // Byte for byte the chunk's files, under the joined group's number.
      for (const char* part : {"geometry", "texture"}) {
        EXPECT_EQ(to[part]["url"], fmt::format("r{}/{:05d}.{}", k, g, part[0] == 'g' ? "tmv" : "tmt"));
        EXPECT_EQ(to[part]["sha256"], from[part]["sha256"]);
        const fs::path src = (g < ga ? path("a") : path("b")) / from[part]["url"].get<std::string>();
        EXPECT_EQ(test::read_text(out / to[part]["url"].get<std::string>()), test::read_text(src));
      }
      EXPECT_EQ(to["key_vertices"], from["key_vertices"]);
      const std::uint64_t group =
          to["geometry"]["bytes"].get<std::uint64_t>() + to["texture"]["bytes"].get<std::uint64_t>();
      bytes += group;
      texture_bytes += to["texture"]["bytes"].get<std::uint64_t>();
      key_vertices += to["key_vertices"].get<double>();
      peak = std::max(peak, 8.0 * static_cast<double>(group) * 30.0 / j["groups"][g]["frames"].get<double>());
    }
    // The rates recomputed over the joined groups: the peak is the larger chunk's.
    EXPECT_EQ(r["bandwidth_bps"], std::llround(peak));
    EXPECT_EQ(r["bandwidth_bps"], std::max(a["renditions"][k]["bandwidth_bps"].get<std::int64_t>(),
                                           b["renditions"][k]["bandwidth_bps"].get<std::int64_t>()));
    EXPECT_EQ(r["average_bandwidth_bps"], std::llround(8.0 * static_cast<double>(bytes) / (9.0 / 30.0)));
    EXPECT_EQ(r["texture"]["bps"], std::llround(8.0 * static_cast<double>(texture_bytes) / (9.0 / 30.0)));
    EXPECT_EQ(r["key_vertices"], std::llround(key_vertices / static_cast<double>(ga + gb)));
  }
  // It reads back, and decodes as the chunks do one by one: the same meshes and pictures.
  EXPECT_NO_THROW((void)parse_manifest(test::read_text(out / "manifest.json"), "joined"));
  for (std::size_t k = 0; k < 2; ++k) {
    const auto joined = decode(out, k), first = decode(path("a"), k), second = decode(path("b"), k);
    ASSERT_EQ(joined.size(), 9u);
    for (const auto& [f, frame] : joined) {
      const auto& chunk = f < 4 ? first.at(f) : second.at(f - 4);
      EXPECT_EQ(frame.first.positions, chunk.first.positions) << f;
      EXPECT_EQ(frame.first.faces, chunk.first.faces) << f;
      EXPECT_EQ(frame.second, chunk.second) << f;
      EXPECT_FALSE(frame.second.empty());
    }
  }
  // Again over the joined package: a join of one is its copy.
  const PackageConcatResult one = concat_packages({out}, path("joined_again"));
  EXPECT_EQ(test::read_text(path("joined_again") / "r1/00003.tmt"), test::read_text(out / "r1/00003.tmt"));
  EXPECT_EQ(one.manifest.frames, 9u);
}

TEST_F(PackageConcat, GapsOverlapsAndDisagreementsAreRefusedWithNothingWritten) {
  const fs::path out = path("refused");
  std::string e = error_of([&] { (void)concat_packages({path("b"), path("a")}, out); });
  EXPECT_NE(e.find("overlaps or comes before"), std::string::npos) << e;
  e = error_of([&] { (void)concat_packages({path("a"), path("c")}, out); });
  EXPECT_NE(e.find("leaves a gap after"), std::string::npos) << e;
  EXPECT_NE(e.find("input frame 4"), std::string::npos) << e;
  e = error_of([&] { (void)concat_packages({path("whole"), path("b")}, out); });
  EXPECT_NE(e.find("no chunk record"), std::string::npos) << e;
  e = error_of([&] { (void)concat_packages({path("a"), path("b_other_ladder")}, out); });
  EXPECT_NE(e.find("rendition 1: ladder step '0.5:0.001:32:80'"), std::string::npos) << e;
  // Another rate, another unit, another texture size: each named.
  const auto edited = [&](const char* name, const std::function<void(nlohmann::json&)>& edit) {
    const fs::path copy = path(name);
    fs::copy(path("b"), copy, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    nlohmann::json m = manifest(copy);
    edit(m);
    std::ofstream(copy / "manifest.json") << m.dump();
    return copy;
  };
  e = error_of([&] {
    (void)concat_packages({path("a"), edited("fps", [](auto& m) { m["fps"] = 25; })}, out);
  });
  EXPECT_NE(e.find("fps 25, but"), std::string::npos) << e;
  e = error_of([&] {
    (void)concat_packages({path("a"), edited("units", [](auto& m) { m["units"] = "km"; })}, out);
  });
  EXPECT_NE(e.find("units 'km'"), std::string::npos) << e;
  e = error_of([&] {
    (void)concat_packages(
        {path("a"), edited("size", [](auto& m) { m["renditions"][0]["texture"]["width"] = 32; })}, out);
  });
  EXPECT_NE(e.find("rendition 0: texture track"), std::string::npos) << e;
  e = error_of([&] {
    (void)concat_packages({path("a"), edited("tol", [](auto& m) { m["renditions"][0]["tolerance"] = 1.0; })},
                          out);
  });
  EXPECT_NE(e.find("rendition 0: tolerance 1"), std::string::npos) << e;
  e = error_of([&] {
    (void)concat_packages({path("a"), edited("newer", [](auto& m) { m["version"] = "1.9"; })}, out);
  });
  EXPECT_NE(e.find("manifest version 1.9, newer"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
  // The output may not be an input's folder.
  e = error_of([&] { (void)concat_packages({path("a"), path("b")}, path("b")); });
  EXPECT_NE(e.find("it would be lost"), std::string::npos) << e;
}

TEST_F(PackageConcat, ADamagedFileIsNamedAndLeavesTheOutputAsItWas) {
  const fs::path damaged = path("damaged");
  fs::copy(path("b"), damaged, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const nlohmann::json m = manifest(damaged);
  const std::string url = m["renditions"][1]["segments"][1]["geometry"]["url"];
  {
    std::fstream f(damaged / url, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x5a');
  }
  // An output folder holding an earlier join: untouched by the failed one.
  const fs::path out = path("earlier");
  (void)concat_packages({path("a"), path("b")}, out);
  const std::string before = test::read_text(out / "manifest.json");
  const std::string file_before = test::read_text(out / "r0/00000.tmv");
  try {
    (void)concat_packages({path("a"), damaged}, out);
    ADD_FAILURE() << "a damaged file was joined";
  } catch (const DecodeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rendition r1, group 1"), std::string::npos) << what;
    EXPECT_NE(what.find("SHA-256"), std::string::npos) << what;
  }
  EXPECT_EQ(test::read_text(out / "manifest.json"), before);
  EXPECT_EQ(test::read_text(out / "r0/00000.tmv"), file_before);
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // A missing file: named too.
  fs::remove(damaged / url);
  try {
    (void)concat_packages({path("a"), damaged}, path("missing"));
    ADD_FAILURE() << "a missing file was joined";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find(url), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path("missing")));
}

}  // namespace
}  // namespace tempomesh
