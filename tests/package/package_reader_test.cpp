// Reading a package from a folder and over HTTP (a server on a loopback port,
// started and stopped here): only the groups asked for are fetched, every file
// checked, damage named.
#include "tempomesh/package/package_reader.h"

#include "tempomesh/core/error.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/sample/sample.h"
#include "tempomesh/serve/serve.h"

#include "support/shapes.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

struct Package {
  test::TempDir dir;
  fs::path root;
  Package() {
    SampleOptions so;
    so.frames = 9;
    so.target_faces = 3000;
    so.texture_size = 64;
    so.frame_textures = true;
    write_sample(dir.path() / "s", so);
    PackageOptions po;
    po.run.track.key_interval = 3;  // groups 0-2, 3-5, 6-8
    po.run.track.key_topology = false;
    po.run.track.max_error = 1e9;
    po.run.track.max_error_share = 1.0;
    po.run.texture.enabled = true;
    po.ladder = {{1.0, 2.5e-4, 64, 200}, {0.5, 1e-3, 32, 60}};
    root = dir.path() / "pkg";
    (void)package_sequence(Sequence::open((dir.path() / "s/frames").string()), root, po);
  }
  [[nodiscard]] nlohmann::json manifest() const {
    return nlohmann::json::parse(test::read_text(root / "manifest.json"));
  }
};

/// Frames [first, last] of `rendition` (pipeline/source.h reads through PackageReader).
std::map<std::size_t, Mesh> decode(FrameSource& r, std::size_t rendition, std::size_t first, std::size_t last,
                                   std::size_t* pictures = nullptr) {
  struct Frames : FrameWriter {
    std::map<std::size_t, Mesh> out;
    std::size_t* pictures = nullptr;
    void frame(std::size_t f, const Mesh& m, const Image* p) override {
      out[f] = m;
      if (pictures && p && !p->empty()) ++*pictures;
    }
  } frames;
  frames.pictures = pictures;
  r.set_rendition(rendition);
  (void)r.read(first, last, frames);
  return frames.out;
}

FrameSource open(const std::string& source, bool pictures = false) {
  SourceOptions o;
  o.pictures = pictures;
  return FrameSource::open(source, o);
}

TEST(PackageReader, FetchesOnlyTheGroupsOfTheFramesAskedFor) {
  const Package p;
  const nlohmann::json m = p.manifest();
  const std::uint64_t manifest_bytes = fs::file_size(p.root / "manifest.json");
  auto group_bytes = [&](std::size_t rendition, std::size_t g) {
    const auto& s = m["renditions"][rendition]["segments"][g];
    return s["geometry"]["bytes"].get<std::uint64_t>() + s["texture"]["bytes"].get<std::uint64_t>();
  };
  FrameSource local = open(p.root.string(), true);
  ASSERT_EQ(local.manifest()->groups.size(), 3u);
  EXPECT_EQ(local.bytes_read(), manifest_bytes);
  std::size_t pictures = 0;
  const auto frames = decode(local, 1, 4, 5, &pictures);  // group 1 alone
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames.begin()->first, 4u);
  EXPECT_EQ(pictures, 2u);
  EXPECT_EQ(local.bytes_read(), manifest_bytes + group_bytes(1, 1));

  // Over HTTP: the same bytes fetched, the same meshes.
  ServeOptions o;
  o.port = 0;
  PackageServer server(p.root, o);
  server.bind();
  std::thread t([&] { server.run(); });
  FrameSource remote = open(fmt::format("http://127.0.0.1:{}/manifest.json", server.port()), true);
  pictures = 0;
  const auto over_http = decode(remote, 1, 4, 5, &pictures);
  EXPECT_EQ(remote.bytes_read(), manifest_bytes + group_bytes(1, 1));
  ASSERT_EQ(over_http.size(), 2u);
  for (const auto& [f, mesh] : frames) EXPECT_EQ(over_http.at(f).positions, mesh.positions) << f;
  // Frames across a group boundary: both groups; geometry only: no texture file.
  FrameSource again = open(fmt::format("http://127.0.0.1:{}/", server.port()));
  EXPECT_EQ(decode(again, 0, 2, 3).size(), 2u);
  EXPECT_EQ(again.bytes_read(),
            manifest_bytes + m["renditions"][0]["segments"][0]["geometry"]["bytes"].get<std::uint64_t>() +
                m["renditions"][0]["segments"][1]["geometry"]["bytes"].get<std::uint64_t>());
  EXPECT_THROW(open(fmt::format("http://127.0.0.1:{}/nothing/manifest.json", server.port())), IoError);
  server.stop();
  t.join();
}

TEST(PackageReader, ASeekFetchesOneGeometryAndOneTextureSegment) {
  const Package p;
  const nlohmann::json m = p.manifest();
  ServeOptions o;
  o.port = 0;
  std::mutex log_mutex;
  std::vector<std::string> requests;
  o.log = [&](const std::string& line) {
    const std::lock_guard<std::mutex> lock(log_mutex);
    requests.push_back(line);
  };
  PackageServer server(p.root, o);
  server.bind();
  std::thread t([&] { server.run(); });
  const std::uint64_t manifest_bytes = fs::file_size(p.root / "manifest.json");
  for (std::size_t rendition = 0; rendition < 2; ++rendition) {
    for (std::size_t g = 0; g < m["groups"].size(); ++g) {
      {
        const std::lock_guard<std::mutex> lock(log_mutex);
        requests.clear();
      }
      FrameSource r = open(fmt::format("http://127.0.0.1:{}/manifest.json", server.port()), true);
      const std::size_t first = m["groups"][g]["first_frame"];
      std::size_t pictures = 0;
      const auto frames = decode(r, rendition, first, first, &pictures);  // the group's first frame
      ASSERT_EQ(frames.size(), 1u);
      EXPECT_EQ(frames.begin()->first, first);
      EXPECT_EQ(pictures, 1u);
      const auto& seg = m["renditions"][rendition]["segments"][g];
      EXPECT_EQ(r.bytes_read(), manifest_bytes + seg["geometry"]["bytes"].get<std::uint64_t>() +
                                    seg["texture"]["bytes"].get<std::uint64_t>())
          << "rendition " << rendition << " group " << g;
      // The server logs a request after answering it, on the thread that served it: the lines
      // come in any order, the last a moment after the reader has its bytes.
      std::vector<std::string> seen;
      for (int wait = 0; wait < 200; ++wait) {
        {
          const std::lock_guard<std::mutex> lock(log_mutex);
          seen = requests;
        }
        if (seen.size() >= 3) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      {
        const std::lock_guard<std::mutex> lock(log_mutex);
        seen = requests;
      }
      ASSERT_EQ(seen.size(), 3u) << "rendition " << rendition << " group " << g;
      for (const std::string& url : {std::string("manifest.json"), seg["geometry"]["url"].get<std::string>(),
                                     seg["texture"]["url"].get<std::string>()}) {
        EXPECT_EQ(std::count_if(seen.begin(), seen.end(),
                                [&](const std::string& line) {
                                  return line.find("GET /" + url + "\" 200") != std::string::npos;
                                }),
                  1)
            << url;
      }
    }
  }
  server.stop();
  t.join();
}

TEST(PackageReader, DamageIsNamed) {
  const Package p;
  const nlohmann::json m = p.manifest();
  const std::string url = m["renditions"][0]["segments"][2]["geometry"]["url"];
  std::string bytes = test::read_text(p.root / url);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x20);
  std::ofstream(p.root / url, std::ios::binary) << bytes;
  FrameSource r = open(p.root.string());
  EXPECT_EQ(decode(r, 0, 0, 5).size(), 6u);  // the groups before are intact
  try {
    (void)decode(r, 0, 6, 8);
    ADD_FAILURE() << "a damaged group decoded";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("group 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("SHA-256"), std::string::npos) << e.what();
  }
  EXPECT_THROW(decode(r, 5, 0, 0), Error);  // no such rendition
  // A texture segment cut short: named too, its geometry alone still decodes.
  const std::string tex = m["renditions"][1]["segments"][1]["texture"]["url"];
  fs::resize_file(p.root / tex, fs::file_size(p.root / tex) / 2);
  FrameSource again = open(p.root.string());
  EXPECT_EQ(decode(again, 1, 3, 5).size(), 3u);
  FrameSource with_pictures = open(p.root.string(), true);
  std::size_t pictures = 0;
  try {
    (void)decode(with_pictures, 1, 3, 5, &pictures);
    ADD_FAILURE() << "a cut texture segment decoded";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("group 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(tex), std::string::npos) << e.what();
  }
}

TEST(PackageReader, ManifestsThatLieAreRefused) {
  const Package p;
  const nlohmann::json good = p.manifest();
  EXPECT_NO_THROW((void)parse_manifest(good.dump(), "m"));
  auto refused = [](const nlohmann::json& j, const std::string& what) {
    try {
      (void)parse_manifest(j.dump(), "m");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const DecodeError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("m: ", 0), 0u) << e.what();
    }
  };
  nlohmann::json j = good;
  j["version"] = "2.0";
  refused(j, "version 2");
  j = good;
  j["groups"][1]["first_frame"] = 4;
  refused(j, "a gap");
  j = good;
  j["frames"] = 100;
  refused(j, "frames the groups do not hold");
  j = good;
  j["renditions"][0]["segments"][0]["geometry"]["url"] = "../../etc/passwd";
  refused(j, "a path out of the package");
  j = good;
  j["renditions"][1]["segments"].erase(1);
  refused(j, "a missing segment");
  j = good;
  j["renditions"][0]["segments"][0]["texture"]["sha256"] = "xyz";
  refused(j, "a bad hash");
  j = good;
  j["renditions"][0]["segments"][0]["geometry"]["bytes"] = -1;
  refused(j, "a negative size");
  j = good;
  j["renditions"][0]["segments"][0]["geometry"]["bytes"] = 1e300;
  refused(j, "a size beyond 64 bits");
  j = good;
  j["groups"][0]["frames"] = 2.5;
  refused(j, "a fraction of a frame");
  j = good;
  j["frames"] = 1e12;
  j["groups"] = nlohmann::json::array({{{"first_frame", 0}, {"frames", 1000000000000ull}}});
  refused(j, "a trillion frames");
  j = good;
  j["groups"][1]["first_frame"] = 18446744073709551615ull;
  refused(j, "a first frame that wraps");
  for (const char* url : {"r0//00000.tmv", ".hidden/x.tmv", "-r0/x.tmv", "r0/", "r0/./x.tmv"}) {
    j = good;
    j["renditions"][0]["segments"][0]["geometry"]["url"] = url;
    refused(j, url);
  }
  j = good;
  j["fps"] = "30";
  refused(j, "fps as a string");
  j = good;
  j["fps"] = 1e-300;
  refused(j, "an fps whose frames last for ever");
  j = good;
  j["renditions"][0]["texture"]["width"] = 1;
  refused(j, "a picture one texel wide");
  j = good;
  j["renditions"][0]["id"] = "../r0";
  refused(j, "a rendition id that is not rK");
  j = good;
  j["chunk"] = {{"first_input_frame", 5}, {"step", 1}, {"input_frames", 10}};
  refused(j, "a chunk record that runs past its input");
  j["chunk"]["first_input_frame"] = 1;
  EXPECT_EQ(parse_manifest(j.dump(), "m").chunk, (ChunkInfo{1, 1, 10}));
  j["chunk"]["step"] = 0;
  refused(j, "a chunk record of step 0");
  // 1.3: the front, a horizontal unit vector and where it came from.
  j = good;
  j["front"] = {{"direction", {0.6, 0.0, -0.8}}, {"source", "estimated"}};
  const PackageManifest front = parse_manifest(j.dump(), "m");
  ASSERT_TRUE(front.front.has_value());
  EXPECT_LT((front.front->direction - Vec3(0.6, 0.0, -0.8)).norm(), 1e-12);
  EXPECT_EQ(front.front->source, "estimated");
  EXPECT_NE(write_manifest(front).find("\"front\""), std::string::npos);
  EXPECT_LT((parse_manifest(write_manifest(front), "m").front->direction - Vec3(0.6, 0.0, -0.8)).norm(),
            1e-12);
  // Near enough (the text's 3 decimals) is read as exactly horizontal and of length 1.
  j["front"]["direction"] = {0.601, 0.004, -0.8};
  const Vec3 near = parse_manifest(j.dump(), "m").front->direction;
  EXPECT_EQ(near.y(), 0.0);
  EXPECT_NEAR(near.norm(), 1.0, 1e-12);
  // A version that says more than the manifest uses is written as the one it needs.
  nlohmann::json older = good;
  older.erase("front");  // (the sample's package has one, which needs 1.3)
  older["version"] = "1.3";
  EXPECT_EQ(manifest_version(parse_manifest(older.dump(), "m")), std::string("1.1"));
  EXPECT_NE(write_manifest(parse_manifest(older.dump(), "m")).find("\"version\": \"1.1\""),
            std::string::npos);
  j = good;
  j["front"] = {{"direction", {0.6, 0.0, -0.8}}, {"source", "estimated"}};
  j["front"]["direction"] = {0.0, 1.0, 0.0};
  refused(j, "a front straight up");
  j["front"]["direction"] = {2.0, 0.0, 0.0};
  refused(j, "a front of length 2");
  j["front"]["direction"] = {1.0, 0.0};
  refused(j, "a front of two numbers");
  j["front"] = {{"direction", {1.0, 0.0, 0.0}}, {"source", "guessed"}};
  refused(j, "a front from an unknown source");
  j["front"] = "+z";
  refused(j, "a front that is not an object");
  EXPECT_THROW((void)parse_manifest("{not json", "m"), DecodeError);
  EXPECT_THROW((void)parse_manifest(std::string(65u << 20, ' '), "m"), DecodeError);
}

}  // namespace
}  // namespace tempomesh
