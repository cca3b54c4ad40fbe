// End-to-end checks of the tempomesh command line: exit codes and messages.
#include "support/cli.h"
#include "support/shapes.h"
#include "tempomesh/io/glb_export.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

namespace tempomesh {
namespace {

using test::CliResult;

CliResult run(const std::string& args, const test::TempDir& dir) { return test::run_cli(args, dir); }

/// The command fails with one line on stderr that names `file` and says `what`.
void expect_failure(const std::string& args, const test::TempDir& dir, const std::string& file,
                    const std::string& what) {
  const CliResult r = run(args, dir);
  EXPECT_NE(r.code, 0) << args;
  EXPECT_NE(r.code, -1) << args << " crashed";
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

/// An OBJ file from its first vertex (not its header, which names its own .mtl).
std::string obj_body(const std::filesystem::path& obj) {
  const std::string text = test::read_text(obj);
  return text.substr(std::min(text.size(), text.find("\nv ")));
}

/// Whether python3-jsonschema is there to check manifests against docs/schema.
bool have_jsonschema() { return test::run_shell("python3 -c 'import jsonschema' 2>&1").code == 0; }

/// Checks `manifest` against docs/schema/manifest.schema.json (code 0: valid).
CliResult validate_manifest(const std::filesystem::path& manifest) {
  const std::string schema = std::string(TEMPOMESH_SOURCE_DIR) + "/docs/schema/manifest.schema.json";
  return test::run_shell(
      "python3 -c 'import json, sys, jsonschema; jsonschema.validate(json.load(open(sys.argv[1])), "
      "json.load(open(sys.argv[2])))' '" +
      manifest.string() + "' '" + schema + "' 2>&1");
}

TEST(Cli, HelpForEveryVerb) {
  test::TempDir dir;
  for (const char* verb : {"concat", "decode", "encode", "eval", "export", "info", "package", "remesh",
                           "sample", "serve", "track"}) {
    const CliResult r = run(std::string(verb) + " --help", dir);
    EXPECT_EQ(r.code, 0) << verb;
    EXPECT_NE(r.out.find("--json"), std::string::npos) << verb;
    EXPECT_NE(r.out.find("--quiet"), std::string::npos) << verb;
    EXPECT_NE(r.out.find("--verbose"), std::string::npos) << verb;
  }
  const CliResult both = run("info -q -v x.obj", dir);
  EXPECT_NE(both.code, 0);
  EXPECT_NE(both.err.find("excludes"), std::string::npos) << both.err;
  EXPECT_NE(run("", dir).code, 0);
  EXPECT_NE(run("frobnicate", dir).code, 0);
}

TEST(Cli, PackageWritesTheRenditionsAndAManifest) {
  test::TempDir dir;
  ASSERT_EQ(
      run("sample --frames 6 --faces 4000 --texture-size 128 --frame-textures -o " + (dir / "s").string(),
          dir)
          .code,
      0);
  const std::string frames = (dir / "s/frames").string(), pkg = (dir / "pkg").string();
  const std::string options =
      " --key-interval 3 --no-key-topology --max-error-share 1 "
      "--ladder 1:2.5e-4:128:300,0.5:1e-3:64:100 ";
  const CliResult r = run("package --json" + options + frames + " -o " + pkg, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 6);
  EXPECT_EQ(j["groups"], 2);
  ASSERT_EQ(j["renditions"].size(), 2u);
  EXPECT_GT(j["renditions"][0]["kbit_per_s"].get<double>(), j["renditions"][1]["kbit_per_s"].get<double>());
  EXPECT_EQ(j["files"],
            2 * 2 * 2 + 1);  // per rendition and group a geometry and a texture file, the manifest
  const auto m = nlohmann::json::parse(test::read_text(dir / "pkg/manifest.json"));
  EXPECT_EQ(m["renditions"][1]["texture"]["width"], 64);
  EXPECT_TRUE(std::filesystem::exists(dir / "pkg/r1/00001.tmt"));
  // The manifest against its schema (docs/schema), and a damaged one refused.
  if (!have_jsonschema()) {
    std::printf(
        "manifest schema not checked: python3-jsonschema is missing (scripts/setup.sh installs it)\n");
  } else {
    EXPECT_EQ(validate_manifest(dir / "pkg/manifest.json").code, 0)
        << validate_manifest(dir / "pkg/manifest.json").out;
    auto bad = m;
    bad["renditions"][0]["segments"][0]["geometry"]["url"] = "../../etc/passwd";
    std::ofstream(dir / "bad.json") << bad.dump();
    EXPECT_NE(validate_manifest(dir / "bad.json").code, 0);
  }
  // Again: the files exist, so without -y nothing is replaced; with -y the same files again.
  const std::string before = test::read_text(dir / "pkg/manifest.json");
  expect_failure("package -n" + options + frames + " -o " + pkg, dir, "manifest.json", "exists");
  EXPECT_EQ(test::read_text(dir / "pkg/manifest.json"), before);
  ASSERT_EQ(run("package -y" + options + frames + " -o " + pkg, dir).code, 0);
  // Bad ladders: one line, nothing written.
  expect_failure("package --ladder 1:2.5e-4:1024 " + frames + " -o " + (dir / "x").string(), dir, "--ladder",
                 "is not key_ratio");
  expect_failure("package --ladder 3:2.5e-4:1024:600 " + frames + " -o " + (dir / "x").string(), dir,
                 "--ladder", "out of range");
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  // Decoding the package: a damaged group stops the run with one line naming it, or with
  // --skip-damaged is reported and left out.
  {
    std::fstream seg(dir / "pkg/r0/00001.tmv", std::ios::in | std::ios::out | std::ios::binary);
    seg.seekp(40);
    seg.put('\x5a');
  }
  expect_failure("decode " + pkg + " -o " + (dir / "d1").string(), dir, "group 1", "SHA-256");
  const CliResult skip = run("decode --skip-damaged --json " + pkg + " -o " + (dir / "d2").string(), dir);
  ASSERT_EQ(skip.code, 0) << skip.err;
  const auto d = nlohmann::json::parse(skip.out);
  EXPECT_EQ(d["groups_skipped"], 1);
  EXPECT_EQ(d["frames_written"], 3);
  EXPECT_NE(skip.err.find("skipped"), std::string::npos) << skip.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "d2/00002.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir / "d2/00003.obj"));
}

TEST(Cli, ServeAnswersStopsOnSigtermAndRefusesATakenPort) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "pkg");
  std::ofstream(dir / "pkg/manifest.json") << R"({"format":"tempomesh-package"})";
  // The server in the background on a free port (read from its first line), a request, a second
  // server on the same port, then SIGTERM; all bounded by timeouts.
  const std::string tm = TEMPOMESH_CLI;
  std::ofstream(dir / "serve.sh") << "cd '" << dir.path().string() << "'\n"
                                  << "timeout -s KILL 60 '" << tm
                                  << "' serve pkg --port 0 --json >out.json 2>err.txt &\n"
                                  << R"(pid=$!
for i in $(seq 100); do grep -q 'http://' err.txt 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's|.*http://127.0.0.1:\([0-9]*\)/.*|\1|p' err.txt)
python3 -c 'import sys, urllib.request; print(urllib.request.urlopen("http://127.0.0.1:" + sys.argv[1] + "/manifest.json", timeout=10).read().decode())' "$port" >got.txt
)"
                                  << "timeout -s KILL 20 '" << tm
                                  << "' serve pkg --no-player --port \"$port\" >/dev/null 2>taken.txt\n"
                                  << R"(echo $? >taken_code
kill -TERM $pid
wait $pid
echo "$port"
)";
  const CliResult r = test::run_shell("bash '" + (dir / "serve.sh").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string port = r.out.substr(0, r.out.find('\n'));
  ASSERT_FALSE(port.empty());
  EXPECT_NE(test::read_text(dir / "got.txt").find("tempomesh-package"), std::string::npos);
  // The taken port: one line naming it, exit 1 (--no-player: no warning whether or not the web
  // player is built).
  const std::string taken = test::read_text(dir / "taken.txt");
  EXPECT_EQ(std::count(taken.begin(), taken.end(), '\n'), 1) << taken;
  EXPECT_NE(taken.find(":" + port), std::string::npos) << taken;
  EXPECT_EQ(test::read_text(dir / "taken_code"), "1\n");
  // Stopped by SIGTERM: the access log, the report.
  const std::string err = test::read_text(dir / "err.txt");
  EXPECT_NE(err.find("\"GET /manifest.json\" 200"), std::string::npos) << err;
  EXPECT_NE(err.find("stopped by signal 15"), std::string::npos) << err;
  const auto j = nlohmann::json::parse(test::read_text(dir / "out.json"));
  EXPECT_EQ(j["requests"], 1);
  EXPECT_EQ(j["signal"], 15);
  EXPECT_EQ(std::to_string(j["port"].get<int>()), port);
}

TEST(Cli, InfoOnAMesh) {
  test::TempDir dir;
  write_mesh(dir / "cube.obj", test::cube(2.0, true));
  const CliResult text = run((dir / "cube.obj").string(), dir);  // no verb
  EXPECT_NE(text.code, 0);
  const CliResult r = run("info " + (dir / "cube.obj").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("vertices               8"), std::string::npos) << r.out;
  const CliResult j = run("info --json " + (dir / "cube.obj").string(), dir);
  ASSERT_EQ(j.code, 0) << j.err;
  const auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["vertices"], 8);
  EXPECT_EQ(doc["faces"], 12);
  EXPECT_EQ(doc["uvs"], 24);
  EXPECT_EQ(doc["uv_charts"], 6);
  EXPECT_EQ(doc["components"], 1);
  EXPECT_EQ(doc["closed"], true);
  EXPECT_DOUBLE_EQ(doc["area"].get<double>(), 24.0);
}

TEST(Cli, SampleThenInfoOnTheSequence) {
  test::TempDir dir;
  const CliResult s =
      run("sample --frames 3 --faces 2000 --texture-size 32 --json -o " + (dir / "s").string(), dir);
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(nlohmann::json::parse(s.out)["frames"], 3);
  const CliResult r = run("info --json " + (dir / "s/frames/%05d.obj").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["frames"], 3);
  EXPECT_EQ(doc["kind"], "pattern");
  EXPECT_EQ(doc["all_closed"], true);
  EXPECT_EQ(doc["all_manifold"], true);
  EXPECT_EQ(doc["all_uv"], true);
  EXPECT_EQ(doc["per_frame"].size(), 3u);
  EXPECT_EQ(doc["units"], "mm");
}

TEST(Cli, BadInputGivesOneLineAndNonZeroExit) {
  test::TempDir dir;
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_failure("info " + (dir / "nope.obj").string(), dir, "nope.obj", "no such file");
  expect_failure("info " + dir.write("m.xyz", "1 2 3").string(), dir, "m.xyz", "unknown mesh format");
  expect_failure("info " + dir.write("e.obj", "").string(), dir, "e.obj", "no vertices");
  expect_failure("info " + dir.write("nan.obj", tri + "v nan 1 1\nf 1 2 3\n").string(), dir, "nan.obj",
                 "line 4");
  expect_failure("info " + dir.write("inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n").string(), dir,
                 "inf.off", "non-finite");
  expect_failure("info " + dir.write("r.obj", tri + "f 1 2 9\n").string(), dir, "r.obj", "out of range");
  expect_failure("info " + dir.write("n.obj", tri + "f 1 2 -9\n").string(), dir, "n.obj", "out of range");
  expect_failure("info " + dir.write("f2.obj", tri + "f 1 2\n").string(), dir, "f2.obj", "at least 3");
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  ply += std::string(36, '\0');
  expect_failure("info " + dir.write("t.ply", ply + "\x03").string(), dir, "t.ply", "truncated");
  std::string lie = ply;
  lie.replace(lie.find("vertex 3"), 8, "vertex 300000000");
  expect_failure("info " + dir.write("lie.ply", lie).string(), dir, "lie.ply", "300000000");
  expect_failure("info " + dir.write("bad.drc", "DRACO garbage bytes").string(), dir, "bad.drc", "Draco");
  expect_failure("info " + (dir / "frames_%04d.obj").string(), dir, "frames_%04d.obj", "no file matches");
  expect_failure("sample --frames 0 -o " + (dir / "x").string(), dir, "frames", "");
  // A bad command line is exit 2 (CLI11's own codes are 105-109), bad input exit 1.
  EXPECT_EQ(run("info --frobnicate " + (dir / "r.obj").string(), dir).code, 2);
  EXPECT_EQ(run("sample --frames 0 -o " + (dir / "x").string(), dir).code, 2);
  EXPECT_EQ(run("info", dir).code, 2);
  EXPECT_EQ(run("info --frames 3-x " + (dir / "r.obj").string(), dir).code, 2);  // read by the verb
  EXPECT_EQ(run("track --format stl x -o " + (dir / "y").string(), dir).code, 2);
  EXPECT_EQ(run("serve -q -v " + dir.path().string(), dir).code, 2);
  EXPECT_EQ(run("eval --key-frames 1 --ref a.obj --test b.obj", dir).code, 2);  // needs --plot
  EXPECT_EQ(run("info " + (dir / "nope.obj").string(), dir).code, 1);
}

TEST(Cli, EvalReportsDistancesAndPictures) {
  test::TempDir dir;
  Mesh a = test::icosphere(3, 100.0), b = a;
  for (Vec3& p : b.positions) p *= 1.01;  // 1 unit outside everywhere
  write_mesh(dir / "ref.ply", a);
  write_mesh(dir / "test.obj", b);
  const CliResult r = run("eval --json --samples 20000 --ref " + (dir / "ref.ply").string() + " --test " +
                              (dir / "test.obj").string() + " --gt " + (dir / "ref.ply").string() +
                              " --error-map " + (dir / "map.ply").string() + " --histogram " +
                              (dir / "h.svg").string() + " --plot " + (dir / "p.png").string(),
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  const auto& f = doc["per_frame"][0];
  EXPECT_NEAR(f["c2m"]["mean"].get<double>(), 1.0, 0.02);
  EXPECT_GT(f["c2m"]["mean"].get<double>(), 0.0);
  EXPECT_NEAR(f["correspondence"]["mean_abs"].get<double>(), 1.0, 1e-5);  // the PLY holds floats
  EXPECT_NEAR(f["c2m"]["fraction_of_diagonal"]["mean"].get<double>(),
              f["c2m"]["mean"].get<double>() / f["ref_diagonal"].get<double>(), 1e-12);
  EXPECT_GT(f["d1"]["psnr_db"].get<double>(), 20.0);
  EXPECT_EQ(doc["summary"]["frames"], 1);
  EXPECT_EQ(doc["summary"]["units"], "cm");
  for (const char* out : {"map.ply", "h.svg", "p.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / out)) << out;
  EXPECT_EQ(read_mesh(dir / "map.ply").colors.size(), b.positions.size());
  {  // the signed distance itself, as MeshLab's and CloudCompare's scalars: +1 everywhere
    const std::string bytes = test::read_text(dir / "map.ply");
    const std::size_t body = bytes.find("end_header\n");
    ASSERT_NE(bytes.substr(0, body).find("property float quality\nproperty float scalar_signed_distance\n"),
              std::string::npos);
    for (std::size_t v = 0; v < b.positions.size(); v += 97) {
      float q = 0;
      std::memcpy(&q, bytes.data() + body + 11 + v * 23 + 15, sizeof q);
      EXPECT_NEAR(q, 1.0, 0.05) << v;
    }
  }
  const CliResult text =
      run("eval --no-surface --ref " + (dir / "ref.ply").string() + " --test " + (dir / "test.obj").string(),
          dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("units: cm"), std::string::npos) << text.out;
}

TEST(Cli, RemeshWritesAndReports) {
  test::TempDir dir;
  write_mesh(dir / "s.obj", test::icosphere(4, 50.0));
  const CliResult r = run("remesh --json --target-ratio 0.5 --samples 20000 " + (dir / "s.obj").string() +
                              " -o " + (dir / "r.ply").string(),
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["vertices_in"], 2562);
  EXPECT_NEAR(doc["vertices_out"].get<double>(), 1281.0, 400.0);
  EXPECT_GT(doc["fraction_min_angle_ok"].get<double>(), 0.9);
  EXPECT_LT(doc["hausdorff_fraction_of_diagonal"].get<double>(), 0.01);
  EXPECT_EQ(doc["distance_method"], "surface samples");
  EXPECT_EQ(doc["distance_samples_per_side"], 20000);
  EXPECT_EQ(doc["units"], "cm");  // a diagonal of 173: guessed, named once
  EXPECT_EQ(read_mesh(dir / "r.ply").faces.size(), doc["faces_out"].get<std::size_t>());
  // The default report measures vertices against surfaces (no sampling); --no-distance skips it.
  const CliResult cheap = run(
      "remesh --json -y --target-ratio 0.5 " + (dir / "s.obj").string() + " -o " + (dir / "r.ply").string(),
      dir);
  ASSERT_EQ(cheap.code, 0) << cheap.err;
  const auto c = nlohmann::json::parse(cheap.out);
  EXPECT_EQ(c["distance_method"], "vertices");
  const CliResult text = run(
      "remesh -y --target-ratio 0.5 " + (dir / "s.obj").string() + " -o " + (dir / "r.ply").string(), dir);
  EXPECT_NE(text.out.find(fmt::format("Hausdorff {:.4g} cm", c["hausdorff"].get<double>())),
            std::string::npos)
      << text.out;
  EXPECT_GT(c["hausdorff"].get<double>(), 0.0);
  // The sphere's radius is 50: its remesh's vertices sit on its surface, its chords inside.
  EXPECT_LT(c["hausdorff_fraction_of_diagonal"].get<double>(), 0.01);
  EXPECT_NEAR(c["mean_distance"].get<double>(), doc["mean_distance"].get<double>(),
              0.5 * doc["mean_distance"].get<double>());
  const CliResult none = run(
      "remesh --json -y --no-distance " + (dir / "s.obj").string() + " -o " + (dir / "r.ply").string(), dir);
  ASSERT_EQ(none.code, 0) << none.err;
  const auto n = nlohmann::json::parse(none.out);
  EXPECT_FALSE(n.contains("hausdorff"));
  EXPECT_FALSE(n.contains("distance_method"));
  EXPECT_EQ(n["vertices_in"], 2562);
  expect_failure("remesh " + (dir / "none.obj").string() + " -o " + (dir / "x.obj").string(), dir, "none.obj",
                 "no such file");
  expect_failure("remesh " + (dir / "s.obj").string() + " -o " + (dir / "x.stl").string(), dir, "x.stl",
                 "cannot write");
  EXPECT_NE(run("remesh --target-edge 1 --target-ratio 0.5 " + (dir / "s.obj").string() + " -o " +
                    (dir / "x.obj").string(),
                dir)
                .code,
            0);
}

TEST(Cli, TrackWritesGroupsAndReports) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 4 --faces 4000 --texture-size 32 -o " + (dir / "s").string(), dir).code, 0);
  // Only the interval rule here (at 1 000 key vertices the sample's lagging hand is over 0.5 % of them).
  const CliResult r = run("track --json --key-interval 2 --max-error-share 1 " + (dir / "s/frames").string() +
                              " -o " + (dir / "t").string(),
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["frames"], 4);
  ASSERT_EQ(doc["per_frame"].size(), 4u);
  EXPECT_TRUE(doc["per_frame"][0]["key"].get<bool>());
  EXPECT_EQ(doc["per_frame"][0]["rule"], "first");
  EXPECT_EQ(doc["per_frame"][2]["rule"], "interval");
  EXPECT_EQ(doc["key_rules"], nlohmann::json({{"first", 1}, {"interval", 1}}));
  EXPECT_EQ(doc["units"], "mm");
  // A deformed frame has its key's connectivity and UVs.
  ASSERT_FALSE(doc["per_frame"][1]["key"].get<bool>());
  const Mesh k = read_mesh(dir / "t/00000.obj"), f = read_mesh(dir / "t/00001.obj");
  EXPECT_EQ(k.faces, f.faces);
  EXPECT_EQ(k.uv_faces, f.uv_faces);
  EXPECT_TRUE(k.has_uvs());
  expect_failure("track " + (dir / "none").string() + " -o " + (dir / "x").string(), dir, "none", "");
  expect_failure("track --format stl " + (dir / "s/frames").string() + " -o " + (dir / "x").string(), dir,
                 "--format", "obj or ply");
  expect_failure("track --key-face-delta -5 " + (dir / "s/frames").string() + " -o " + (dir / "x").string(),
                 dir, "--key-face-delta", "");
  // A damaged frame stops the run with its name, and the frames written before it are removed again.
  std::filesystem::create_directories(dir / "bad");
  for (const char* name : {"00000.obj", "00001.obj"})
    std::filesystem::copy_file(dir / "s/frames" / name, dir / "bad" / name);
  std::ofstream(dir / "bad/00002.obj") << "v 0 0 0\nf 1 2 3\n";
  expect_failure("track " + (dir / "bad").string() + " -o " + (dir / "out").string(), dir, "00002.obj", "");
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(Cli, TrackRebakesEachFramesTextureOntoItsKey) {
  // The sample's frames share one texture; --textures names a folder of one
  // image per frame instead (copies), and --textures-out writes each frame's
  // re-baked into its key's layout, which the tracked frames' materials name.
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 3 --faces 4000 --texture-size 64 -o " + (dir / "s").string(), dir).code, 0);
  std::filesystem::create_directories(dir / "tex");
  for (const char* name : {"a1.png", "a2.png", "a10.png"})
    std::filesystem::copy_file(dir / "s/frames/texture.png", dir / "tex" / name);
  const CliResult r = run("track --json --key-interval 3 --max-error-share 1 " + (dir / "s/frames").string() +
                              " --textures " + (dir / "tex").string() + " --textures-out " +
                              (dir / "baked").string() + " -o " + (dir / "t").string(),
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(test::listing(dir / "baked"), (std::vector<std::string>{"00000.png", "00001.png", "00002.png"}));
  EXPECT_EQ(doc["per_frame"][0]["texture"]["source"], (dir / "tex/a1.png").string());
  EXPECT_EQ(doc["per_frame"][2]["texture"]["source"], (dir / "tex/a10.png").string());
  // One group, its middle frame remeshed: its own texture is the group's atlas, the others
  // (the key frame too) are re-baked onto it.
  ASSERT_TRUE(doc["per_frame"][0]["key"].get<bool>());
  ASSERT_FALSE(doc["per_frame"][1]["key"].get<bool>());
  ASSERT_TRUE(doc["per_frame"][1]["remeshed"].get<bool>());
  EXPECT_FALSE(doc["per_frame"][1]["texture"].contains("transferred"));
  for (int f : {0, 2}) {
    ASSERT_FALSE(doc["per_frame"][f]["remeshed"].get<bool>());
    EXPECT_EQ(doc["per_frame"][f]["remeshed_frame"], 1);
    const auto& t = doc["per_frame"][f]["texture"];
    EXPECT_GT(t["transferred"].get<std::size_t>(), 1000u) << f;
    EXPECT_LT(t["kept"].get<std::size_t>(), t["transferred"].get<std::size_t>() / 5)
        << f;  // measured 108 of 1300
  }
  // The tracked frame's material names its own texture.
  EXPECT_EQ(test::read_text(dir / "baked/00000.png").size() > 0, true);
  EXPECT_NE(test::read_text(dir / "t/00001.mtl").find("map_Kd ../baked/00001.png"), std::string::npos)
      << test::read_text(dir / "t/00001.mtl");
  // Frames without a texture: one line, nothing written.
  std::filesystem::create_directories(dir / "bare");
  write_mesh(dir / "bare/00000.obj", test::cube(1.0, true));
  write_mesh(dir / "bare/00001.obj", test::cube(1.0, true));
  expect_failure("track " + (dir / "bare").string() + " --textures-out " + (dir / "b2").string() + " -o " +
                     (dir / "t2").string(),
                 dir, "00000.obj", "no texture to re-bake");
  EXPECT_FALSE(std::filesystem::exists(dir / "b2"));
  EXPECT_FALSE(std::filesystem::exists(dir / "t2"));
  // A texture that is not an image: its name in the message, nothing written.
  std::ofstream(dir / "tex/a2.png") << "not an image";
  expect_failure("track " + (dir / "s/frames").string() + " --textures " + (dir / "tex").string() +
                     " --textures-out " + (dir / "b3").string() + " -o " + (dir / "t3").string(),
                 dir, "a2.png", "not a PNG or JPEG");
  EXPECT_FALSE(std::filesystem::exists(dir / "b3"));
  // Not one image per frame.
  std::ofstream(dir / "tex/a11.png") << "x";
  expect_failure("track " + (dir / "s/frames").string() + " --textures " + (dir / "tex").string() + " -o " +
                     (dir / "t4").string(),
                 dir, "tex", "4 images for 3 frames");
}

TEST(Cli, EvalBadInput) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  write_mesh(dir / "a/0.obj", test::cube());
  write_mesh(dir / "a/1.obj", test::cube());
  write_mesh(dir / "b/0.obj", test::cube());
  const std::string a = (dir / "a").string(), b = (dir / "b").string(), cube = (dir / "a/0.obj").string();
  expect_failure("eval --ref " + a + " --test " + b, dir, "has 2 frames", "paired frame by frame");
  expect_failure("eval --ref " + cube + " --test " + (dir / "none.ply").string(), dir, "none.ply",
                 "no such file");
  expect_failure("eval --ref " + cube + " --test " + dir.write("e.obj", "").string(), dir, "e.obj",
                 "no vertices");
  expect_failure("eval --ref " +
                     dir.write("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n").string() +
                     " --test " + cube,
                 dir, "nan.off", "non-finite");
  expect_failure("eval --ref " + cube + " --test " + cube + " --gt " +
                     dir.write("g.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").string(),
                 dir, "frame 0", "ground truth has 3 vertices");
  expect_failure("eval --ref " + cube + " --test " + cube + " --plot " + (dir / "p.gif").string(), dir,
                 "p.gif", ".svg or .png");
  expect_failure("eval --ref " + cube, dir, "--test", "required");
}

}  // namespace
}  // namespace tempomesh

namespace tempomesh {
namespace {

TEST(Cli, DecodeCopiesTheTextureTheStreamNames) {
  // Geometry only: the key frames name their texture file, relative to the stream's folder
  // (or by its name alone when it lies elsewhere, as here: copy it beside the stream).
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 3 --faces 2000 --texture-size 32 -o " + (dir / "s").string(), dir).code, 0);
  std::filesystem::create_directories(dir / "out");
  const std::string tmv = (dir / "out/s.tmv").string();
  ASSERT_EQ(run("encode --no-texture-track " + (dir / "s/frames").string() + " -o " + tmv, dir).code, 0);
  auto texture_files = [&] {
    const CliResult i = run("info --json " + tmv, dir);
    EXPECT_EQ(i.code, 0) << i.err;
    return nlohmann::json::parse(i.out)["texture_files"];
  };
  const auto missing = texture_files();
  ASSERT_EQ(missing.size(), 1u) << missing;
  EXPECT_EQ(missing[0]["reference"], "texture.png");
  EXPECT_FALSE(missing[0]["found"].get<bool>());
  // Not there: decoded all the same, with a warning naming it.
  const CliResult warned = run("decode " + tmv + " -o " + (dir / "d1").string(), dir);
  ASSERT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find("texture.png"), std::string::npos) << warned.err;
  EXPECT_NE(warned.err.find("is not there"), std::string::npos) << warned.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "d1/texture.png"));
  // Beside the stream: copied beside the decoded frames, which name the copy.
  std::filesystem::copy_file(dir / "s/frames/texture.png", dir / "out/texture.png");
  EXPECT_TRUE(texture_files()[0]["found"].get<bool>());
  const CliResult d = run("decode --json " + tmv + " -o " + (dir / "d2").string(), dir);
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(d.err.find("warning"), std::string::npos) << d.err;
  EXPECT_EQ(nlohmann::json::parse(d.out)["texture_files_copied"], 1);
  EXPECT_EQ(test::read_text(dir / "d2/texture.png"), test::read_text(dir / "s/frames/texture.png"));
  EXPECT_NE(test::read_text(dir / "d2/00002.mtl").find("map_Kd texture.png\n"), std::string::npos);
  const Mesh decoded = read_mesh(dir / "d2/00002.obj");
  EXPECT_EQ(std::filesystem::path(decoded.texture_path), dir / "d2/texture.png");
  // Decoded beside the stream: the texture is already there, nothing to copy or replace.
  const CliResult beside = run("decode --json " + tmv + " -o " + (dir / "out").string(), dir);
  ASSERT_EQ(beside.code, 0) << beside.err;
  EXPECT_EQ(nlohmann::json::parse(beside.out)["texture_files_copied"], 0);
  EXPECT_NE(test::read_text(dir / "out/00000.mtl").find("map_Kd texture.png\n"), std::string::npos);
}

TEST(Cli, EncodeInfoDecodeEval) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 5 --faces 4000 --texture-size 32 -o " + (dir / "s").string(), dir).code, 0);
  const std::string frames = (dir / "s/frames").string(), tmv = (dir / "s.tmv").string();
  const CliResult e = run(
      "encode --json --key-interval 3 --no-key-topology --max-error-share 1 " + frames + " -o " + tmv, dir);
  ASSERT_EQ(e.code, 0) << e.err;
  const auto enc = nlohmann::json::parse(e.out);
  ASSERT_EQ(enc["per_frame"].size(), 5u);
  EXPECT_EQ(enc["key_frames"], 2);
  EXPECT_EQ(enc["key_rules"], nlohmann::json({{"first", 1}, {"interval", 1}}));
  EXPECT_TRUE(enc["per_frame"][0]["key"].get<bool>());
  EXPECT_TRUE(enc["per_frame"][3]["key"].get<bool>());
  EXPECT_EQ(enc["totals"]["residual"]["bytes"].get<std::uint64_t>(), std::filesystem::file_size(tmv));
  EXPECT_GT(enc["per_frame"][1]["raw"]["file_bytes"].get<std::uint64_t>(),
            enc["per_frame"][1]["residual"]["bytes"].get<std::uint64_t>());
  EXPECT_LE(enc["per_frame"][1]["residual"]["vertices"].get<std::size_t>(),
            enc["per_frame"][1]["remeshed"]["vertices"].get<std::size_t>());

  const CliResult i = run("info --json " + tmv, dir);
  ASSERT_EQ(i.code, 0) << i.err;
  const auto info = nlohmann::json::parse(i.out);
  EXPECT_EQ(info["frames"], 5);
  EXPECT_EQ(info["segments"], 2);
  EXPECT_TRUE(info["uvs"].get<bool>());
  EXPECT_DOUBLE_EQ(info["tolerance"].get<double>(), enc["tolerance"].get<double>());

  const CliResult d = run("decode --json " + tmv + " -o " + (dir / "d").string(), dir);
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(nlohmann::json::parse(d.out)["frames_written"], 5);
  const Mesh k = read_mesh(dir / "d/00000.obj"), f = read_mesh(dir / "d/00002.obj");
  EXPECT_EQ(k.faces, f.faces);  // one connectivity per group
  EXPECT_TRUE(f.has_uvs());
  {  // Coordinates with the decimals a hundredth of the tolerance needs, no more.
    const double tolerance = enc["tolerance"].get<double>();
    const auto wanted = static_cast<std::size_t>(std::ceil(std::log10(0.5 / (tolerance / 100))));
    std::istringstream text(test::read_text(dir / "d/00002.obj"));
    std::size_t most = 0, lines = 0;
    for (std::string line; std::getline(text, line);) {
      if (line.rfind("v ", 0) != 0) continue;
      ++lines;
      std::istringstream words(line.substr(2));
      for (std::string w; words >> w;) {
        const std::size_t dot = w.find('.');
        if (dot != std::string::npos) most = std::max(most, w.size() - dot - 1);
      }
    }
    EXPECT_EQ(lines, f.positions.size());
    EXPECT_GT(most, 0u);
    EXPECT_LE(most, wanted) << "tolerance " << tolerance;
  }
  // Quality against the input frames.
  const CliResult q =
      run("eval --json --samples 20000 --ref " + frames + " --test " + (dir / "d").string(), dir);
  ASSERT_EQ(q.code, 0) << q.err;
  const auto ev = nlohmann::json::parse(q.out);
  EXPECT_GT(ev["summary"]["d1_psnr_db"]["lowest"].get<double>(), 50.0);
  // encode said how far the decoded frames are from the input: eval's C2M of them, to the
  // decimals the decoded OBJs keep.
  const double c2m = ev["summary"]["c2m_mean_abs"]["mean_over_frames"], tol = enc["tolerance"];
  EXPECT_NEAR(enc["input_distance"]["mean"].get<double>(), c2m, 0.01 * tol);
  EXPECT_NEAR(enc["input_distance"]["max"].get<double>(), ev["summary"]["c2m_max_abs"]["worst"].get<double>(),
              0.01 * tol);
  EXPECT_NE(e.out.find("\"input_distance\""), std::string::npos);
  // The lag check, the same in both: the bound four tolerances, the 99.9th percentile and the
  // frames beyond it (eval of decoded OBJs has no stream's tolerance: given the same bound).
  const double bound = enc["lag"]["bound"];
  EXPECT_NEAR(bound, 4.0 * tol, 1e-12);
  const CliResult lag = run("eval --json --no-surface --lag-bound " + fmt::format("{:.17g}", bound) +
                                " --ref " + frames + " --test " + (dir / "d").string(),
                            dir);
  ASSERT_EQ(lag.code, 0) << lag.err;
  const auto lj = nlohmann::json::parse(lag.out);
  EXPECT_NEAR(enc["input_distance"]["p999_max"].get<double>(),
              lj["summary"]["c2m_p999_abs"]["worst"].get<double>(), 0.01 * tol);
  EXPECT_EQ(enc["lag"]["lagging_frames"], lj["summary"]["lag"]["lagging_frames"]);
  // At 2 000 samples D1 is at its sampling floor: eval says so, and the point-to-surface PSNR,
  // which has none, reads higher.
  const CliResult q2 =
      run("eval --json --samples 2000 --ref " + frames + " --test " + (dir / "d").string(), dir);
  ASSERT_EQ(q2.code, 0) << q2.err;
  const auto ev2 = nlohmann::json::parse(q2.out);
  const auto& summary = ev2["summary"];
  const double d1 = summary["d1_psnr_db"]["mean_over_frames"],
               floor = summary["d1_psnr_db"]["floor"]["mean_over_frames"];
  EXPECT_GT(d1, floor - 1.0);
  // All 5 frames with gcc's encode; clang's (the sanitizer tree's: its floating-point code
  // tracks a little differently) leaves one frame just over 1 dB from the floor.
  EXPECT_GE(summary["d1_frames_at_floor"], 4);
  EXPECT_LE(summary["d1_frames_at_floor"], 5);
  ASSERT_EQ(summary["warnings"].size(), 1u);
  EXPECT_NE(summary["warnings"][0].get<std::string>().find("sampling floor"), std::string::npos);
  EXPECT_NE(q2.err.find("warning: D1 PSNR is within 1 dB of its sampling floor"), std::string::npos)
      << q2.err;
  EXPECT_GT(summary["surface_psnr_db"]["mean_over_frames"].get<double>(), d1 + 3.0);
  {  // -q: the warning only in the report; -v: a line per frame.
    const CliResult quiet =
        run("eval -q --json --samples 2000 --ref " + frames + " --test " + (dir / "d").string(), dir);
    ASSERT_EQ(quiet.code, 0) << quiet.err;
    EXPECT_TRUE(quiet.err.empty()) << quiet.err;
    EXPECT_EQ(nlohmann::json::parse(quiet.out)["summary"]["warnings"].size(), 1u);
    const CliResult verbose =
        run("eval -v --samples 2000 --ref " + frames + " --test " + (dir / "d").string(), dir);
    ASSERT_EQ(verbose.code, 0) << verbose.err;
    EXPECT_NE(verbose.err.find("tempomesh: eval: frame 4 ("), std::string::npos) << verbose.err;
    const CliResult decode_v = run("decode -v -y " + tmv + " -o " + (dir / "d").string(), dir);
    ASSERT_EQ(decode_v.code, 0) << decode_v.err;
    EXPECT_NE(decode_v.err.find("tempomesh: decode: frame 4 -> "), std::string::npos) << decode_v.err;
    const CliResult encode_v = run(
        "encode -v -y --key-interval 3 --no-key-topology --max-error-share 1 " + frames + " -o " + tmv, dir);
    ASSERT_EQ(encode_v.code, 0) << encode_v.err;
    EXPECT_NE(encode_v.err.find("tempomesh: encode: frame 3 ("), std::string::npos) << encode_v.err;
    EXPECT_NE(encode_v.err.find("key (interval)"), std::string::npos) << encode_v.err;
  }
  EXPECT_TRUE(ev2["per_frame"][0]["d1"]["floor_db"].is_number());
  EXPECT_TRUE(ev2["per_frame"][0]["surface"]["psnr_db"].is_number());
  // Not at 20 000 (this stream's D1 is lower than the default's): no warning.
  EXPECT_TRUE(ev["summary"]["warnings"].empty());
  EXPECT_LT(ev["summary"]["d1_psnr_db"]["mean_over_frames"].get<double>(),
            ev["summary"]["d1_psnr_db"]["floor"]["mean_over_frames"].get<double>() - 1.0);
  {  // The plot marks the stream's key frames (0 and 3), from the stream or encode's report.
    const std::string report = dir.write("encode.json", e.out).string();
    for (const std::string& from : {tmv, report}) {
      const std::string svg = (dir / "p.svg").string();
      const CliResult p = run("eval -y --no-surface --plot " + svg + " --key-frames-from " + from +
                                  " --ref " + frames + " --test " + (dir / "d").string(),
                              dir);
      ASSERT_EQ(p.code, 0) << p.err;
      const std::string text = test::read_text(svg);
      EXPECT_NE(text.find(">key frames<"), std::string::npos) << from;
      std::size_t grey = 0;
      for (std::size_t at = text.find("stroke=\"#969696\" stroke-width=\"1.00\""); at != std::string::npos;
           at = text.find("stroke=\"#969696\" stroke-width=\"1.00\"", at + 1))
        ++grey;
      EXPECT_EQ(grey, 3u) << from;  // two key frames and the legend's swatch
    }
    expect_failure("eval --no-surface --plot " + (dir / "q.svg").string() + " --key-frames-from " +
                       dir.write("bad.json", "{\"frames\": 3}").string() + " --ref " + frames + " --test " +
                       (dir / "d").string(),
                   dir, "bad.json", "per_frame");
    EXPECT_FALSE(std::filesystem::exists(dir / "q.svg"));
  }
  // The text report names the floor next to D1.
  const CliResult text = run("eval --samples 20000 --ref " + frames + " --test " + (dir / "d").string(), dir);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("sampling floor"), std::string::npos) << text.out;

  // --frames decodes only what it asks for.
  const CliResult r = run("decode --frames 3-4 " + tmv + " -o " + (dir / "r").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "r/00002.obj"));
  EXPECT_TRUE(std::filesystem::exists(dir / "r/00004.obj"));
  expect_failure("decode --frames 9- " + tmv + " -o " + (dir / "n").string(), dir, "s.tmv", "no frame");
  expect_failure("decode --frames x " + tmv + " -o " + (dir / "n").string(), dir, "--frames x", "expected");
}

TEST(Cli, FramesEveryAndFileListsOnEveryVerb) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 6 --faces 2000 --texture-size 16 -o " + (dir / "s").string(), dir).code, 0);
  const std::string frames = (dir / "s/frames").string();
  auto file = [&](int i) { return (dir / fmt::format("s/frames/{:05d}.obj", i)).string(); };
  {  // info: frames 1 and 3 of 6, listed by their number in the input.
    const CliResult r = run("info --json --frames 1-4 --every 2 " + frames, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["frames"], 2);
    EXPECT_EQ(doc["frames_in_input"], 6);
    ASSERT_EQ(doc["per_frame"].size(), 2u);
    EXPECT_EQ(doc["per_frame"][0]["input_frame"], 1);
    EXPECT_EQ(doc["per_frame"][1]["frame"], 1);
    EXPECT_EQ(doc["per_frame"][1]["input_frame"], 3);
    EXPECT_EQ(doc["per_frame"][1]["file"], file(3));
    const CliResult list = run("info --per-frame --frames 2 " + frames, dir);
    ASSERT_EQ(list.code, 0) << list.err;
    EXPECT_NE(list.out.find("1 frames of 6"), std::string::npos) << list.out;
    EXPECT_NE(list.out.find("00002.obj"), std::string::npos) << list.out;
  }
  {  // track: a file list, and a range whose frames keep their input numbers.
    const CliResult l = run("track --json " + file(4) + " " + file(1) + " -o " + (dir / "l").string(), dir);
    ASSERT_EQ(l.code, 0) << l.err;
    const auto doc = nlohmann::json::parse(l.out);
    EXPECT_EQ(doc["frames"], 2);
    EXPECT_EQ(doc["input"], "2 files");
    EXPECT_EQ(doc["per_frame"][0]["input"], file(4));
    const CliResult r =
        run("track -v --json --frames 2-5 --every 2 " + frames + " -o " + (dir / "t").string(), dir);
    EXPECT_NE(r.err.find("tempomesh: track: frame 1 (" + file(4) + ") -> 00004.obj"), std::string::npos)
        << r.err;
    ASSERT_EQ(r.code, 0) << r.err;
    const auto t = nlohmann::json::parse(r.out);
    EXPECT_EQ(t["frames"], 2);
    EXPECT_EQ(t["per_frame"][1]["input_frame"], 4);
    EXPECT_TRUE(std::filesystem::exists(dir / "t/00002.obj"));
    EXPECT_TRUE(std::filesystem::exists(dir / "t/00004.obj"));
    EXPECT_FALSE(std::filesystem::exists(dir / "t/00000.obj"));
    EXPECT_FALSE(std::filesystem::exists(dir / "t/00003.obj"));
  }
  const std::string tmv = (dir / "e.tmv").string();
  {  // encode: frames 1, 3, 5 at half the input's rate.
    const CliResult r =
        run("encode --json --no-texture-track --frames 1- --every 2 --fps 24 " + frames + " -o " + tmv, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["frames"], 3);
    EXPECT_DOUBLE_EQ(doc["fps"].get<double>(), 12.0);
    EXPECT_EQ(doc["per_frame"][2]["input_frame"], 5);
    EXPECT_EQ(doc["per_frame"][2]["input"], file(5));
    const CliResult i = run("info --json " + tmv, dir);
    ASSERT_EQ(i.code, 0) << i.err;
    EXPECT_EQ(nlohmann::json::parse(i.out)["frames"], 3);
    expect_failure("info --frames 1 " + tmv, dir, "e.tmv", "mesh sequence");
  }
  {  // decode: every other frame of the stream, numbered by the stream's frames.
    const CliResult r = run("decode --json --every 2 " + tmv + " -o " + (dir / "d").string(), dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["frames_written"], 2);
    EXPECT_TRUE(std::filesystem::exists(dir / "d/00000.obj"));
    EXPECT_FALSE(std::filesystem::exists(dir / "d/00001.obj"));
    EXPECT_TRUE(std::filesystem::exists(dir / "d/00002.obj"));
  }
  {  // eval: decoded stream frames 0 and 2 are input frames 1 and 5.
    const CliResult r = run("eval --json --samples 5000 --ref " + frames +
                                " --ref-frames 1-5 --ref-every 4 --test " + (dir / "d").string(),
                            dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    ASSERT_EQ(doc["per_frame"].size(), 2u);
    EXPECT_EQ(doc["per_frame"][1]["ref_frame"], 5);
    EXPECT_EQ(doc["per_frame"][1]["test_frame"], 1);  // d/00002.obj, the second file of d
    EXPECT_EQ(doc["per_frame"][1]["test"], (dir / "d/00002.obj").string());
    EXPECT_EQ(doc["per_frame"][1]["ref"], file(5));
    const double tolerance = nlohmann::json::parse(run("info --json " + tmv, dir).out)["tolerance"];
    EXPECT_LT(doc["per_frame"][1]["c2m"]["mean_abs"].get<double>(), 10 * tolerance);
    // Files on the command line, and a frame set against another one: not zero.
    const CliResult w = run("eval --json --no-surface --ref " + file(0) + " " + file(1) + " --test " +
                                frames + " --test-frames 2-3",
                            dir);
    ASSERT_EQ(w.code, 0) << w.err;
    EXPECT_GT(nlohmann::json::parse(w.out)["per_frame"][0]["c2m"]["mean_abs"].get<double>(), 0.0);
  }
  expect_failure("track --frames 3-1 " + frames + " -o " + (dir / "x").string(), dir, "--frames 3-1",
                 "empty");
  expect_failure("encode --frames 10- " + frames + " -o " + (dir / "x.tmv").string(), dir, "--frames 10-",
                 "has frames 0 to 5");
  expect_failure("eval --ref " + frames + " --test " + frames + " --ref-frames x", dir, "--ref-frames x",
                 "expected");
  {  // --frames and --every choose both sides' frames: frames 0 and 3 against themselves.
    const CliResult r = run("eval --json --no-surface --every 3 --ref " + frames + " --test " + frames, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    ASSERT_EQ(doc["per_frame"].size(), 2u);
    EXPECT_EQ(doc["per_frame"][1]["test_frame"], 3);
    EXPECT_DOUBLE_EQ(doc["per_frame"][1]["c2m"]["mean_abs"].get<double>(), 0.0);
  }
  const CliResult zero = run("info --every 0 " + frames, dir);
  EXPECT_NE(zero.code, 0);
  EXPECT_NE(zero.err.find("--every"), std::string::npos) << zero.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

TEST(Cli, ConcatJoinsChunksEncodedApartIntoOneStream) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 6 --faces 3000 --texture-size 64 -o " + (dir / "s").string(), dir).code, 0);
  const std::string frames = (dir / "s/frames").string();
  const auto encode_at = [&](int texels) {
    return fmt::format(
        "encode --key-interval 2 --no-key-topology --max-error-share 1 --texture-size {} "
        "--texture-quantizer 30 {}",
        texels, frames);
  };
  const std::string encode = encode_at(32);
  const std::string a = (dir / "a.tmv").string(), b = (dir / "b.tmv").string(),
                    all = (dir / "all.tmv").string();
  ASSERT_EQ(run(encode + " --frames 0-2 -o " + a, dir).code, 0);
  const CliResult eb = run(encode + " --json --frames 3-5 -o " + b, dir);
  ASSERT_EQ(eb.code, 0) << eb.err;
  // A chunk takes its defaults from the input's first frame, as every other chunk does.
  const auto ia = nlohmann::json::parse(run("info --json " + a, dir).out);
  const auto ib = nlohmann::json::parse(run("info --json " + b, dir).out);
  EXPECT_EQ(ia["version"], "1.2");
  EXPECT_EQ(ia["tolerance"], ib["tolerance"]);
  EXPECT_EQ(ib["chunk"], nlohmann::json({{"first_input_frame", 3}, {"step", 1}, {"input_frames", 6}}));
  EXPECT_NE(run("info " + b, dir).out.find("input frames 3-5 of 6"), std::string::npos);

  const CliResult c = run("concat --json " + a + " " + b + " -o " + all, dir);
  ASSERT_EQ(c.code, 0) << c.err;
  const auto doc = nlohmann::json::parse(c.out);
  EXPECT_EQ(doc["frames"], 6);
  EXPECT_EQ(doc["segments"], ia["segments"].get<int>() + ib["segments"].get<int>());
  EXPECT_EQ(doc["parts"][1]["first_frame"], 3);
  EXPECT_EQ(doc["bytes"].get<std::uint64_t>(), std::filesystem::file_size(all));
  // The segments' bytes: the chunks' files less their headers, indexes and records.
  // (One header of 112 bytes, one 32-byte chunk record, and the index's 12 fixed bytes fewer.)
  EXPECT_EQ(std::filesystem::file_size(all) + 112 + 32 + 12,
            std::filesystem::file_size(a) + std::filesystem::file_size(b));
  const auto info = nlohmann::json::parse(run("info --json " + all, dir).out);
  EXPECT_EQ(info["chunk"]["input_frames"], 6);
  EXPECT_EQ(info["texture"]["width"], 32);

  // The joined stream decodes as the chunks do, file for file (meshes and pictures).
  ASSERT_EQ(run("decode " + all + " -o " + (dir / "d").string(), dir).code, 0);
  ASSERT_EQ(run("decode " + a + " -o " + (dir / "da").string(), dir).code, 0);
  ASSERT_EQ(run("decode " + b + " -o " + (dir / "db").string(), dir).code, 0);
  const auto body = [&](const std::string& name) { return obj_body(dir / (name + ".obj")); };
  for (int f = 0; f < 6; ++f) {
    const std::string joined = fmt::format("d/{:05d}", f);
    const std::string part = f < 3 ? fmt::format("da/{:05d}", f) : fmt::format("db/{:05d}", f - 3);
    EXPECT_GT(body(joined).size(), 1000u) << joined;
    EXPECT_EQ(body(joined), body(part)) << joined;
    EXPECT_EQ(test::read_text(dir / (joined + ".png")), test::read_text(dir / (part + ".png"))) << joined;
  }

  expect_failure("concat " + b + " " + a + " -o " + (dir / "x.tmv").string(), dir, "a.tmv",
                 "overlaps or comes before");
  expect_failure("concat " + a + " " + a + " -o " + (dir / "x.tmv").string(), dir, "a.tmv",
                 "overlaps or comes before");
  expect_failure("concat -y " + a + " " + b + " -o " + a, dir, "a.tmv", "input");
  ASSERT_EQ(run(encode_at(16) + " -y --frames 3-5 -o " + b, dir).code, 0);
  expect_failure("concat " + a + " " + b + " -o " + (dir / "x.tmv").string(), dir, "b.tmv", "texture track");
  const std::string whole = (dir / "whole.tmv").string();
  ASSERT_EQ(run(encode + " --no-texture-track -o " + whole, dir).code, 0);
  expect_failure("concat " + whole + " " + a + " -o " + (dir / "x.tmv").string(), dir, "whole.tmv",
                 "no chunk record");
  EXPECT_FALSE(std::filesystem::exists(dir / "x.tmv"));
}

TEST(Cli, ConcatJoinsPackagesMadeApart) {
  test::TempDir dir;
  ASSERT_EQ(
      run("sample --frames 6 --faces 4000 --texture-size 128 --frame-textures -o " + (dir / "s").string(),
          dir)
          .code,
      0);
  const std::string frames = (dir / "s/frames").string();
  const std::string package =
      "package --key-interval 2 --no-key-topology --max-error-share 1 --ladder "
      "1:2.5e-4:64:300,0.5:1e-3:32:100 --front=-z " +
      frames;
  const std::string a = (dir / "a").string(), b = (dir / "b").string(), all = (dir / "all").string();
  ASSERT_EQ(run(package + " --frames 0-2 -o " + a, dir).code, 0);
  ASSERT_EQ(run(package + " --frames 3-5 -o " + b, dir).code, 0);
  const auto mb = nlohmann::json::parse(test::read_text(dir / "b/manifest.json"));
  EXPECT_EQ(mb["chunk"], nlohmann::json({{"first_input_frame", 3}, {"step", 1}, {"input_frames", 6}}));
  EXPECT_EQ(mb["version"], "1.3");  // the front given
  EXPECT_EQ(mb["front"], nlohmann::json({{"direction", {0.0, 0.0, -1.0}}, {"source", "given"}}));

  const CliResult c =
      run("concat --json " + a + " " + (dir / "b/manifest.json").string() + " -o " + all, dir);
  ASSERT_EQ(c.code, 0) << c.err;
  const auto doc = nlohmann::json::parse(c.out);
  EXPECT_EQ(doc["frames"], 6);
  EXPECT_EQ(doc["groups"], 4);  // 0-1, 2 | 3-4, 5
  EXPECT_EQ(doc["files"], 2 * 2 * 4 + 1);
  EXPECT_EQ(doc["parts"][1]["first_frame"], 3);
  EXPECT_EQ(doc["chunk"]["input_frames"], 6);
  ASSERT_EQ(doc["renditions"].size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(test::read_text(dir / "all/manifest.json"))["front"], mb["front"]);
  if (have_jsonschema()) {
    const CliResult valid = validate_manifest(dir / "all/manifest.json");
    EXPECT_EQ(valid.code, 0) << valid.out;
  }
  // The joined package decodes as the two do, file for file (meshes and pictures).
  ASSERT_EQ(run("decode " + all + " -o " + (dir / "d").string(), dir).code, 0);
  ASSERT_EQ(run("decode " + a + " -o " + (dir / "da").string(), dir).code, 0);
  ASSERT_EQ(run("decode " + b + " -o " + (dir / "db").string(), dir).code, 0);
  for (int f = 0; f < 6; ++f) {
    const std::string joined = fmt::format("d/{:05d}", f);
    const std::string part = f < 3 ? fmt::format("da/{:05d}", f) : fmt::format("db/{:05d}", f - 3);
    const std::string mesh = obj_body(dir / (joined + ".obj"));
    EXPECT_GT(mesh.size(), 1000u) << joined;
    EXPECT_TRUE(mesh == obj_body(dir / (part + ".obj"))) << joined;
    EXPECT_TRUE(test::read_text(dir / (joined + ".png")) == test::read_text(dir / (part + ".png"))) << joined;
  }
  // Again: the files exist, so without -y nothing is replaced; refusals name the input.
  const std::string before = test::read_text(dir / "all/manifest.json");
  expect_failure("concat -n " + a + " " + b + " -o " + all, dir, "manifest.json", "exists");
  EXPECT_EQ(test::read_text(dir / "all/manifest.json"), before);
  ASSERT_EQ(run("concat -y " + a + " " + b + " -o " + all, dir).code, 0);
  EXPECT_EQ(test::read_text(dir / "all/manifest.json"), before);
  expect_failure("concat " + b + " " + a + " -o " + (dir / "x").string(), dir, "a/manifest.json",
                 "overlaps or comes before");
  expect_failure("concat -y " + a + " " + b + " -o " + b, dir, "b", "input");
  std::ofstream(dir / "whole.tmv") << "not read";
  expect_failure("concat " + a + " " + (dir / "whole.tmv").string() + " -o " + (dir / "x").string(), dir, "a",
                 "a package among streams");
  ASSERT_EQ(run(package + " -o " + (dir / "whole").string(), dir).code, 0);
  expect_failure("concat " + (dir / "whole").string() + " " + b + " -o " + (dir / "x").string(), dir,
                 "whole/manifest.json", "no chunk record");
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));

  // A cluster task's chunk (--chunks): the same package as --frames gives; a retried task
  // finds it finished and leaves it; at another ladder it is not finished (and exists).
  const std::string task = package + " --chunks 2 --chunk 1 -o " + (dir / "p_%d").string();
  ASSERT_EQ(run(task, dir).code, 0);
  EXPECT_EQ(test::read_text(dir / "p_1/manifest.json"), test::read_text(dir / "b/manifest.json"));
  const auto written = std::filesystem::last_write_time(dir / "p_1/manifest.json");
  const CliResult retry = run(task + " --json", dir);
  ASSERT_EQ(retry.code, 0) << retry.err;
  EXPECT_EQ(nlohmann::json::parse(retry.out)["skipped"], true);
  EXPECT_EQ(std::filesystem::last_write_time(dir / "p_1/manifest.json"), written);
  const std::string other =
      "package --key-interval 2 --no-key-topology --max-error-share 1 --ladder 1:2.5e-4:64:200 " + frames +
      " --chunks 2 --chunk 1 -o " + (dir / "p_%d").string();
  expect_failure(other, dir, "manifest.json", "exists");
  expect_failure(task + " --no-texture-track", dir, "manifest.json", "exists");
}

/// Sets an environment variable for the commands a test runs, and puts it back after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_.c_str(), old_->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

TEST(Cli, EncodeChunksTakeTheirNumberFromTheClusterAndSkipFinishedWork) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 6 --faces 3000 --texture-size 64 -o " + (dir / "s").string(), dir).code, 0);
  const std::string base =
      "encode --key-interval 2 --no-key-topology --max-error-share 1 --no-texture-track " +
      (dir / "s/frames").string();
  const std::string encode = base + " --chunks 3 -o " + (dir / "c.tmv").string();
  const ScopedEnv no_slurm("SLURM_ARRAY_TASK_ID", nullptr);
  const ScopedEnv no_job("JOB_COMPLETION_INDEX", nullptr);
  expect_failure(encode, dir, "--chunks", "which chunk?");
  expect_failure(encode + " --chunk 3", dir, "--chunks 3", "no chunk 3");
  expect_failure(base + " --chunks 7 --chunk 0 -o " + (dir / "c.tmv").string(), dir, "s/frames",
                 "only 6 frames");
  expect_failure(fmt::format("{} --chunks 3 --chunk 0 -o {}/c%%.tmv", base, dir.path().string()), dir,
                 "c%%.tmv", "the chunk's number");

  // --chunk, then a Kubernetes Indexed Job's index, then Slurm's: _NNNNN before the extension.
  ASSERT_EQ(run(encode + " --chunk 0", dir).code, 0);
  {
    const ScopedEnv job("JOB_COMPLETION_INDEX", "1");
    const CliResult r = run(encode + " --json", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["chunk"], nlohmann::json({{"index", 1}, {"chunks", 3}}));
  }
  {
    const ScopedEnv slurm("SLURM_ARRAY_TASK_ID", "2");
    ASSERT_EQ(run(encode, dir).code, 0);
  }
  for (int i = 0; i < 3; ++i) {
    const auto info = nlohmann::json::parse(
        run(fmt::format("info --json {}/c_{:05d}.tmv", dir.path().string(), i), dir).out);
    EXPECT_EQ(info["frames"], 2) << i;
    EXPECT_EQ(info["chunk"],
              nlohmann::json({{"first_input_frame", 2 * i}, {"step", 1}, {"input_frames", 6}}));
  }

  // A retried task finds its chunk finished and leaves it as it is, even without -y.
  const auto first = dir / "c_00000.tmv";
  const std::string before = test::read_text(first);
  const auto written = std::filesystem::last_write_time(first);
  const CliResult again = run(encode + " --chunk 0 --json", dir);
  ASSERT_EQ(again.code, 0) << again.err;
  const auto skipped = nlohmann::json::parse(again.out);
  EXPECT_EQ(skipped["skipped"], true);
  EXPECT_EQ(skipped["last_input_frame"], 1);
  EXPECT_NE(run(encode + " --chunk 0", dir).out.find("encoded already; nothing to do"), std::string::npos);
  EXPECT_EQ(test::read_text(first), before);
  EXPECT_EQ(std::filesystem::last_write_time(first), written);
  // A chunk of other settings is not the finished work: without -y it is refused, not replaced.
  const CliResult other = run(encode + " --chunk 0 --tolerance 0.5", dir);
  EXPECT_NE(other.code, 0);
  EXPECT_NE(other.err.find("exists; -y replaces it"), std::string::npos) << other.err;
  EXPECT_EQ(test::read_text(first), before);

  const std::string all = (dir / "all.tmv").string();
  const CliResult joined =
      run(fmt::format("concat --json {0}/c_00000.tmv {0}/c_00001.tmv {0}/c_00002.tmv -o {1}",
                      dir.path().string(), all),
          dir);
  ASSERT_EQ(joined.code, 0) << joined.err;
  EXPECT_EQ(nlohmann::json::parse(joined.out)["frames"], 6);
}

TEST(Cli, EncodeCarriesEveryFramesTextureToTheDecodedFrames) {
  test::TempDir dir;
  ASSERT_EQ(run("sample --frames 6 --faces 4000 --texture-size 128 -o " + (dir / "s").string(), dir).code, 0);
  const std::string frames = (dir / "s/frames").string(), tmv = (dir / "t.tmv").string();
  const std::string schedule = " --key-interval 3 --no-key-topology --max-error-share 1 ";
  const CliResult e = run(
      "encode --json" + schedule + "--texture-size 64 --texture-quantizer 20 " + frames + " -o " + tmv, dir);
  // (64 texels: the input's 128 scaled down.)
  ASSERT_EQ(e.code, 0) << e.err;
  const auto enc = nlohmann::json::parse(e.out);
  ASSERT_TRUE(enc["texture"].is_object()) << e.out;
  EXPECT_EQ(enc["texture"]["codec"], "av1");
  EXPECT_EQ(enc["texture"]["width"], 64);
  EXPECT_EQ(enc["texture"]["height"], 64);
  std::uint64_t sum = 0;
  for (const auto& f : enc["per_frame"]) {
    EXPECT_GT(f["texture"]["bytes"].get<std::uint64_t>(), 0u);
    EXPECT_EQ(f["texture"]["quantizer"], 20);
    sum += f["texture"]["bytes"].get<std::uint64_t>();
  }
  EXPECT_EQ(sum, enc["texture"]["bytes"].get<std::uint64_t>());

  const auto info = nlohmann::json::parse(run("info --json " + tmv, dir).out);
  EXPECT_EQ(info["version"], "1.1");
  EXPECT_EQ(info["texture"]["codec"], "av1");
  EXPECT_EQ(info["texture"]["webcodecs_codec"], "av01.0.00M.08");
  EXPECT_GT(info["texture"]["bytes"].get<std::uint64_t>(), sum);  // plus 8 bytes per segment, 4 per packet
  EXPECT_NE(run("info " + tmv, dir).out.find("texture track          av1 64x64"), std::string::npos);

  // Each frame's picture beside its mesh, named relative to it: the folder can move.
  ASSERT_EQ(run("decode " + tmv + " -o " + (dir / "d").string(), dir).code, 0);
  EXPECT_NE(test::read_text(dir / "d/00004.mtl").find("map_Kd 00004.png"), std::string::npos);
  std::filesystem::rename(dir / "d", dir / "moved");
  const Mesh m = read_mesh(dir / "moved/00004.obj");
  EXPECT_EQ(m.texture_path, (dir / "moved/00004.png").string());
  EXPECT_TRUE(std::filesystem::exists(m.texture_path));
  // Colour against the input frames (their one shared texture), both directions.
  auto colour = [&](const std::string& decoded) {
    const CliResult q = run("eval --json --samples 20000 --ref " + frames + " --test " + decoded, dir);
    EXPECT_EQ(q.code, 0) << q.err;
    return nlohmann::json::parse(q.out)["summary"]["colour"];
  };
  const auto c64 = colour((dir / "moved").string());
  ASSERT_TRUE(c64.is_object());
  EXPECT_EQ(c64["frames"], 6);
  EXPECT_GT(c64["y_psnr_db"]["lowest"].get<double>(), 18.0);
  // The second group decodes alone: its frames' pictures are those of the whole decode.
  ASSERT_EQ(run("decode --frames 4-5 " + tmv + " -o " + (dir / "r").string(), dir).code, 0);
  EXPECT_EQ(test::read_text(dir / "r/00004.png"), test::read_text(dir / "moved/00004.png"));
  EXPECT_EQ(test::read_text(dir / "r/00005.png"), test::read_text(dir / "moved/00005.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r/00003.png"));

  // At the input's size, carrying each frame's texture beats freezing the key's
  // (geometry only: the decoded frames name the key frame's texture), although
  // every frame here has the same picture: re-baking at the decoded positions
  // undoes the tracked vertices' slide along the surface. Measured: lowest
  // Y 23.5 against 21.4 dB, mean 25.8 against 25.0 (the sample's detailed
  // 128-texel atlas on 4 000 faces; the metric's own floor is far above).
  ASSERT_EQ(
      run("encode" + schedule + "--texture-quantizer 20 " + frames + " -o " + (dir / "f.tmv").string(), dir)
          .code,
      0);
  ASSERT_EQ(run("decode " + (dir / "f.tmv").string() + " -o " + (dir / "fd").string(), dir).code, 0);
  ASSERT_EQ(
      run("encode --no-texture-track" + schedule + frames + " -o " + (dir / "g.tmv").string(), dir).code, 0);
  ASSERT_EQ(run("decode " + (dir / "g.tmv").string() + " -o " + (dir / "gd").string(), dir).code, 0);
  const auto tracked = colour((dir / "fd").string()), frozen = colour((dir / "gd").string());
  EXPECT_GT(tracked["y_psnr_db"]["lowest"].get<double>(), frozen["y_psnr_db"]["lowest"].get<double>() + 1.0);
  EXPECT_GT(tracked["y_psnr_db"]["mean_over_frames"].get<double>(),
            frozen["y_psnr_db"]["mean_over_frames"].get<double>());
  // Error maps coloured by colour (CIEDE2000 per vertex, green to red): the decoded frames with
  // their own pictures, and with grey pictures instead (much redder).
  std::filesystem::create_directories(dir / "grey");
  for (int k = 0; k < 6; ++k) {
    Image grey(64, 64);
    std::fill(grey.rgb.begin(), grey.rgb.end(), std::uint8_t{128});
    std::ofstream(dir / "grey" / (std::to_string(k) + ".png"), std::ios::binary) << encode_png(grey);
  }
  auto redness = [&](const std::string& options, const std::string& map) {
    const CliResult q = run("eval --samples 2000 --error-map-by colour --error-map " + (dir / map).string() +
                                "_%05d.ply --ref " + frames + " --test " + (dir / "fd").string() + options,
                            dir);
    EXPECT_EQ(q.code, 0) << q.err;
    const Mesh coloured = read_mesh(dir / (map + "_00004.ply"));
    EXPECT_EQ(coloured.colors.size(), coloured.positions.size());
    double red = 0.0;
    for (const Rgb& c : coloured.colors) red += int{c[0]} - int{c[1]};
    return red / static_cast<double>(std::max<std::size_t>(1, coloured.colors.size()));
  };
  EXPECT_LT(redness("", "own") + 50.0, redness(" --test-textures " + (dir / "grey").string(), "grey"));
  std::filesystem::create_directories(dir / "nt");  // the decoded frames without their materials
  for (int k = 0; k < 6; ++k) {
    const std::string name = fmt::format("{:05d}.obj", k);
    std::istringstream in(test::read_text(dir / "fd" / name));
    std::ofstream out(dir / "nt" / name);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("mtllib", 0) != 0 && line.rfind("usemtl", 0) != 0) out << line << '\n';
  }
  expect_failure("eval --error-map-by colour --error-map " + (dir / "bare_%05d.ply").string() + " --ref " +
                     frames + " --test " + (dir / "nt").string(),
                 dir, "00000.obj", "needs a texture on both");
  EXPECT_FALSE(std::filesystem::exists(dir / "bare_00000.ply"));
  // VP9, and geometry only (a 1.0 stream).
  ASSERT_EQ(run("encode" + schedule + "--texture-codec vp9 --texture-size 32 " + frames + " -o " +
                    (dir / "v.tmv").string(),
                dir)
                .code,
            0);
  EXPECT_EQ(
      nlohmann::json::parse(run("info --json " + (dir / "v.tmv").string(), dir).out)["texture"]["codec"],
      "vp9");
  const auto plain = nlohmann::json::parse(run("info --json " + (dir / "g.tmv").string(), dir).out);
  EXPECT_EQ(plain["version"], "1.0");
  EXPECT_TRUE(plain["texture"].is_null());

  // Bad input: one line, nothing written.
  expect_failure("encode --texture-codec h264 " + frames + " -o " + (dir / "x.tmv").string(), dir, "h264",
                 "expected av1 or vp9");
  std::filesystem::create_directories(dir / "tex");
  for (int k = 0; k < 6; ++k)
    std::filesystem::copy_file(dir / "s/frames/texture.png", dir / "tex" / (std::to_string(k) + ".png"));
  std::ofstream(dir / "tex/4.png") << "not an image";
  expect_failure("encode" + schedule + frames + " --textures " + (dir / "tex").string() + " -o " +
                     (dir / "x.tmv").string(),
                 dir, "4.png", "not a PNG or JPEG");
  EXPECT_FALSE(std::filesystem::exists(dir / "x.tmv"));
}

/// The Khronos glTF validator's verdict on `files` (tools/gltf_validate); "" when it is not
/// installed (then said once on stdout).
std::string validate_gltf(const std::vector<std::filesystem::path>& files) {
  const std::string root = TEMPOMESH_SOURCE_DIR;
  if (test::run_shell("command -v node >/dev/null 2>&1").code != 0 ||
      !std::filesystem::exists(root + "/node_modules/gltf-validator")) {
    std::printf("glTF files not validated: node or the npm packages are missing (npm ci)\n");
    return "";
  }
  std::string cmd = "cd '" + root + "' && node tools/gltf_validate/gltf_validate.mjs --json";
  for (const auto& f : files) cmd += " '" + f.string() + "'";
  const CliResult r = test::run_shell(cmd + " 2>&1");
  EXPECT_EQ(r.code, 0) << r.out;
  return r.out;
}

TEST(Cli, ExportAndDecodeGlbPlayEveryDecodedFrame) {
  test::TempDir dir;
  ASSERT_EQ(
      run("sample --frames 6 --faces 3000 --texture-size 64 --frame-textures -o " + (dir / "s").string(), dir)
          .code,
      0);
  const std::string tmv = (dir / "s.tmv").string();
  ASSERT_EQ(run("encode --key-interval 3 --no-key-topology --max-error 1e9 --max-error-share 1 "
                "--texture-bitrate 300 " +
                    (dir / "s/frames").string() + " -o " + tmv,
                dir)
                .code,
            0);
  ASSERT_EQ(run("decode " + tmv + " -o " + (dir / "obj").string(), dir).code, 0);

  // decode --format glb: one file per group, each frame its own mesh and texture (a texture track).
  const CliResult per = run("decode --json --format glb " + tmv + " -o " + (dir / "glb").string(), dir);
  ASSERT_EQ(per.code, 0) << per.err;
  const auto pj = nlohmann::json::parse(per.out);
  ASSERT_EQ(pj["glb"].size(), 2U);
  EXPECT_EQ(pj["glb"][1]["file"], (dir / "glb/00003.glb").string());
  EXPECT_EQ(pj["glb"][1]["layout"], "frames");
  EXPECT_EQ(pj["glb"][1]["images"], 3);
  EXPECT_FALSE(std::filesystem::exists(dir / "glb/00000.png"));  // embedded, not beside

  // export: one file, both groups on one timeline; read back frame by frame (the glTF reader
  // bakes the animation) against the decoded OBJ frames.
  const CliResult all = run("export --json " + tmv + " -o " + (dir / "all.glb").string(), dir);
  ASSERT_EQ(all.code, 0) << all.err;
  const auto aj = nlohmann::json::parse(all.out)["glb"][0];
  EXPECT_EQ(aj["groups"], 2);
  EXPECT_EQ(aj["frames"], 6);
  EXPECT_NEAR(aj["seconds"].get<double>(), 6.0 / 30.0, 1e-9);
  const double error = aj["max_position_error"].get<double>();  // mm
  EXPECT_LE(error, 0.05);  // sqrt(3)/2 of a 16-bit step over the sample's ~1.8 m: 0.024 mm
  GltfAnimationOptions ro;
  ro.weld_positions = false;
  const GltfAnimation anim(dir / "all.glb", ro);
  std::size_t offset = 0;  // faces of the frames' meshes before frame k's
  for (std::size_t k = 0; k < 6; ++k) {
    const Mesh obj = read_mesh(dir / fmt::format("obj/{:05}.obj", k));
    const Mesh baked = anim.frame(k);
    ASSERT_GE(baked.faces.size(), offset + obj.faces.size());
    double worst = 0;
    for (std::size_t f = 0; f < obj.faces.size(); ++f)
      for (std::size_t c = 0; c < 3; ++c)
        worst = std::max(
            worst,
            (baked.positions[baked.faces[offset + f][c]] * 1000.0 - obj.positions[obj.faces[f][c]]).norm());
    // glTF is in metres (the stream's mm scaled by the node); the OBJ rounds to 1/100 of the tolerance.
    EXPECT_LE(worst, error + 0.01) << "frame " << k;
    offset += obj.faces.size();
  }

  // The morph layout, every other frame (played at 15 fps): one texture per group, said once.
  const CliResult morph =
      run("export --json --glb-layout morph --every 2 " + tmv + " -o " + (dir / "m.glb").string(), dir);
  ASSERT_EQ(morph.code, 0) << morph.err;
  const auto mj = nlohmann::json::parse(morph.out)["glb"][0];
  EXPECT_EQ(mj["frames"], 3);
  EXPECT_EQ(mj["morph_targets"], 1);  // frames 0, 2 | 4: one target in the first group
  EXPECT_NEAR(mj["seconds"].get<double>(), 3.0 / 15.0, 1e-9);
  EXPECT_NE(morph.err.find("one texture per group"), std::string::npos) << morph.err;
  // A package: the units come from its group streams (the manifest names none).
  ASSERT_EQ(
      run("package -q --key-interval 3 --no-key-topology --max-error-share 1 --ladder 1:2.5e-4:64:300 " +
              (dir / "s/frames").string() + " -o " + (dir / "pkg").string(),
          dir)
          .code,
      0);
  const CliResult pkg =
      run("export --json " + (dir / "pkg").string() + " -o " + (dir / "p.glb").string(), dir);
  ASSERT_EQ(pkg.code, 0) << pkg.err;
  EXPECT_EQ(nlohmann::json::parse(pkg.out)["glb"][0]["frames"], 6);
  EXPECT_EQ(pkg.err.find("unit"), std::string::npos) << pkg.err;
  std::vector<std::filesystem::path> files = {dir / "all.glb", dir / "m.glb", dir / "glb/00000.glb",
                                              dir / "p.glb"};
  if (glb_meshopt_available()) {  // the CLI is built on the same library
    const CliResult mo = run("export --json --meshopt " + tmv + " -o " + (dir / "mo.glb").string(), dir);
    ASSERT_EQ(mo.code, 0) << mo.err;
    EXPECT_LT(nlohmann::json::parse(mo.out)["glb"][0]["geometry_bytes"].get<double>(),
              aj["geometry_bytes"].get<double>());
    files.push_back(dir / "mo.glb");
  }
  // The Khronos validator: no error in any of them.
  const std::string report = validate_gltf(files);
  if (!report.empty()) {
    const auto v = nlohmann::json::parse(report);
    for (const auto& f : v) EXPECT_EQ(f["errors"], 0) << f.dump();
  }

  // Bad command lines and outputs: one line, nothing written.
  expect_failure("export " + tmv + " -o " + (dir / "x.obj").string(), dir, "x.obj", "writes a .glb");
  expect_failure("export -n " + tmv + " -o " + (dir / "all.glb").string(), dir, "all.glb", "exists");
  expect_failure("export " + tmv + " -o " + tmv, dir, "s.tmv", ".glb");
  expect_failure("decode --format gltf " + tmv + " -o " + (dir / "x").string(), dir, "--format", "glb");
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

TEST(Cli, TheSoundTrackFromEncodeToDecodeExportAndPackage) {
  test::TempDir dir;
  const std::string d = dir.path().string();
  ASSERT_EQ(run("sample --frames 20 --faces 1000 -o " + d + "/s", dir).code, 0);
  ASSERT_TRUE(std::filesystem::exists(dir / "s/audio.wav"));
  const std::string encode =
      "encode " + d + "/s/frames --no-texture-track --key-interval 10 -o " + d + "/a.tmv";
  CliResult r = run(encode + " --audio " + d + "/s/audio.wav --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json e = nlohmann::json::parse(r.out);
  EXPECT_EQ(e["sound"]["channels"], 1);
  EXPECT_EQ(e["sound"]["samples"], 20 * 1600);
  EXPECT_EQ(e["sound"]["target_kbit_per_s"], 48);
  r = run("info " + d + "/a.tmv", dir);
  EXPECT_NE(r.out.find("sound track            opus, mono, 0.667 s at 48000 Hz"), std::string::npos) << r.out;
  // decode: the frames' sound beside them, 16-bit: 44 bytes of header and 2 a sample.
  r = run("decode " + d + "/a.tmv --frames 5-14 --every 2 -o " + d + "/out --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["sound_file"], d + "/out/audio.wav");
  EXPECT_EQ(std::filesystem::file_size(dir / "out/audio.wav"), 44u + 2 * 10 * 1600);
  ASSERT_EQ(run("decode " + d + "/a.tmv --no-audio -o " + d + "/quiet", dir).code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "quiet/audio.wav"));
  // --webm: the sound (and a texture track, where there is one) as one WebM file.
  r = run("decode " + d + "/a.tmv --no-audio -o " + d + "/w --webm " + d + "/a.webm --json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json w = nlohmann::json::parse(r.out)["webm"];
  EXPECT_EQ(w["sound"], true);
  EXPECT_EQ(w["video"], false);
  EXPECT_EQ(w["frames"], 20);
  EXPECT_EQ(std::filesystem::file_size(dir / "a.webm"), w["bytes"].get<std::size_t>());
  EXPECT_EQ(test::read_text(dir / "a.webm").substr(0, 4), "\x1a\x45\xdf\xa3");  // EBML
  EXPECT_EQ(run("decode " + d + "/a.tmv -o " + d + "/w2 --webm " + d + "/a.mkv", dir).code, 2);
  // export: the sound beside the .glb, of the same name.
  ASSERT_EQ(run("export " + d + "/a.tmv -o " + d + "/a.glb", dir).code, 0);
  EXPECT_EQ(std::filesystem::file_size(dir / "a.wav"), 44u + 2 * 20 * 1600);
  // package: one sound track in the manifest (1.2), valid against its schema.
  r = run("package " + d + "/s/frames --no-texture-track --key-interval 10 --audio " + d +
              "/s/audio.wav -o " + d + "/pkg",
          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(test::read_text(dir / "pkg/manifest.json"));
  EXPECT_EQ(m["version"], m.contains("front") ? "1.3" : "1.2");  // a sound track, a front if found
  EXPECT_EQ(m["sound"]["segments"].size(), m["groups"].size());
  if (have_jsonschema()) {
    EXPECT_EQ(validate_manifest(dir / "pkg/manifest.json").code, 0);
  }
  r = run("info " + d + "/pkg", dir);
  EXPECT_NE(r.out.find("sound track            opus, mono"), std::string::npos) << r.out;
  // Bad sound: one line naming the file, nothing written, nothing lost.
  const std::string again = "encode " + d + "/s/frames --no-texture-track -o " + d + "/b.tmv";
  expect_failure(again + " --audio " + dir.write("not.wav", "RIFF but not really").string(), dir, "not.wav",
                 "not a sound file");
  expect_failure(again + " --audio " + d + "/nope.wav", dir, "nope.wav", "no such file");
  if (test::run_shell("mkfifo " + d + "/fifo.wav").code == 0)
    expect_failure(again + " --audio " + d + "/fifo.wav", dir, "fifo.wav", "not a regular file");
  EXPECT_EQ(run(again + " --audio " + d + "/s/audio.wav --audio-bitrate 2", dir).code, 2);
  EXPECT_EQ(run(again + " --audio " + d + "/s/audio.wav --audio-offset nan", dir).code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "b.tmv"));
  // The sound file is an input: never an output.
  expect_failure("encode " + d + "/s/frames --no-texture-track -o " + d + "/s/audio.wav --audio " + d +
                     "/s/audio.wav -y",
                 dir, "audio.wav", "input");
  EXPECT_EQ(std::filesystem::file_size(dir / "s/audio.wav"), 44u + 2 * 20 * 1600);
}

TEST(Cli, DecodeBadStreams) {
  test::TempDir dir;
  const std::string streams = TEMPOMESH_TEST_STREAMS;
  expect_failure("decode " + streams + "/fail_bad_magic.tmv -o " + (dir / "a").string(), dir,
                 "fail_bad_magic.tmv", "not a .tmv stream");
  expect_failure("info " + streams + "/fail_version.tmv", dir, "fail_version.tmv",
                 "unsupported format version");
  expect_failure("decode " + streams + "/damaged_segment1.tmv -o " + (dir / "b").string(), dir, "segment 1",
                 "checksum");
  EXPECT_FALSE(std::filesystem::exists(dir / "b"));  // nothing left behind
  // info reads headers and the index (and the key frames' texture references), not payloads.
  const CliResult damaged_info = run("info --json " + streams + "/damaged_segment1.tmv", dir);
  EXPECT_EQ(damaged_info.code, 0) << damaged_info.err;
  // --skip-damaged: the other segment decodes, the damage is a warning.
  const CliResult r = run(
      "decode --json --skip-damaged " + streams + "/damaged_segment1.tmv -o " + (dir / "c").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["frames_written"], 5);
  EXPECT_EQ(doc["damaged_segments"].size(), 1u);
  EXPECT_NE(r.err.find("segment 1"), std::string::npos);
  expect_failure("encode " + (dir / "none").string() + " -o " + (dir / "x.tmv").string(), dir, "none", "");
  EXPECT_FALSE(std::filesystem::exists(dir / "x.tmv"));
}

}  // namespace
}  // namespace tempomesh
