// The command line against hostile input: crafted files (one small file per
// defect class in tests/hostile/files/, see its README), odd file types,
// outputs that name inputs or files that exist, damaged streams and signals.
// Every case once crashed, hung, used memory out of proportion or lost a file.
#include "support/cli.h"
#include "support/shapes.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <thread>

namespace tempomesh {
namespace {

using test::CliResult;
using test::TempDir;

const std::filesystem::path kFiles = TEMPOMESH_HOSTILE_FILES;

using test::listing;
std::string slurp(const std::filesystem::path& p) { return test::read_text(p); }

/// Exit `code` (1: an error; 2: a bad command line; not a crash or a time-out) with one line on
/// stderr naming `file` and saying `what`.
void expect_refused(const CliResult& r, const std::string& file, const std::string& what, int code = 1) {
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
}

// --- crafted files ---

TEST(Hostile, DracoPositionsOfTheWrongShapeAreRefused) {
  TempDir dir;
  // These overflowed the reader's stack (GetValue copies the attribute's whole stride).
  for (const char* name :
       {"draco_position_64_floats.drc", "draco_position_8_doubles.drc", "draco_position_4_floats.drc"}) {
    SCOPED_TRACE(name);
    expect_refused(test::run_cli("info " + (kFiles / name).string(), dir, 30), name, "Draco positions have");
  }
  // Three float64s are positions: converted, not copied over a float[3].
  const CliResult r =
      test::run_cli("info --json " + (kFiles / "draco_position_3_doubles.drc").string(), dir, 30);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"vertices\": 3"), std::string::npos) << r.out;
}

TEST(Hostile, PlyElementWithoutPropertiesAndAHugeCountIsSkipped) {
  TempDir dir;
  // Counted through 2^63 - 1 empty entries before (no bytes to run out of).
  const CliResult r =
      test::run_cli("info --json " + (kFiles / "ply_element_without_properties.ply").string(), dir, 30);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"faces\": 1"), std::string::npos) << r.out;
}

TEST(Hostile, PlyAsciiListCountBeyondItsTypeIsRefused) {
  TempDir dir;
  // Found by fuzzing: an ASCII list count declared "uchar" read as 4.4e102,
  // then converted to a size (undefined behaviour; UBSan stopped on it).
  expect_refused(test::run_cli("info " + (kFiles / "ply_ascii_list_count_4e102.ply").string(), dir, 30),
                 "ply_ascii_list_count_4e102.ply", "file is truncated (list of");
}

TEST(Hostile, MaterialLibrariesThatAreNotFilesAreRefused) {
  TempDir dir;
  expect_refused(test::run_cli("info " + (kFiles / "obj_mtllib_dev_zero.obj").string(), dir, 30),
                 "obj_mtllib_dev_zero.obj: mtllib /dev/zero", "is a device");
  expect_refused(test::run_cli("info " + (kFiles / "obj_mtllib_folder.obj").string(), dir, 30),
                 "obj_mtllib_folder.obj: mtllib .", "is a folder");
}

TEST(Hostile, InputsThatAreNotRegularFilesAreRefusedAtOnce) {
  TempDir dir;
  const auto fifo = dir / "frame.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::filesystem::create_symlink("/dev/zero", dir / "zero.obj");
  std::filesystem::create_symlink("/dev/zero", dir / "zero.tmv");
  // Before: blocked for ever on the FIFO, read /dev/zero until memory ran out.
  expect_refused(test::run_cli("info " + fifo.string(), dir, 30), "frame.obj", "is a FIFO");
  expect_refused(test::run_cli("info " + (dir / "zero.obj").string(), dir, 30), "zero.obj", "is a device");
  expect_refused(test::run_cli("info " + (dir / "zero.tmv").string(), dir, 30), "zero.tmv", "is a device");
  expect_refused(
      test::run_cli("decode " + (dir / "zero.tmv").string() + " -o " + (dir / "d").string(), dir, 30),
      "zero.tmv", "is a device");
  EXPECT_FALSE(std::filesystem::exists(dir / "d"));  // the refused run made no folder
}

TEST(Hostile, GltfThatOnceCrashedHungOrReadOutOfBoundsIsRefused) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"gltf_node_cycle.gltf", "is its own ancestor (a cycle)"},        // recursed until out of memory
      {"gltf_accessor_without_data_2e26.gltf", "values without data"},  // allocated 3 GB
      {"gltf_byte_offset_near_2e64.gltf", "reads past the end of its buffer"},  // wrapped the bounds check
      {"gltf_count_2e64.gltf", "reads past the end of its buffer"},             // "internal error"
      {"gltf_clip_of_1e9_seconds.gltf", "more than a sequence may have"},       // baked until out of memory
  };
  for (const auto& [name, what] : cases) {
    SCOPED_TRACE(name);
    expect_refused(test::run_cli("info " + (kFiles / name).string(), dir, 30), name, what);
  }
  // 200 000 nested arrays in "extras" (made here: 400 KB of brackets) overflowed the parser's stack.
  const std::string deep = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(200000, '[') +
                           std::string(200000, ']') + "}";
  expect_refused(test::run_cli("info " + dir.write("deep.gltf", deep).string(), dir, 30), "deep.gltf",
                 "JSON nests deeper than 256 levels");
  // The same inside a GLB's JSON chunk.
  std::string glb = "glTF";
  const auto u32 = [&](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(static_cast<std::uint32_t>(20 + deep.size()));
  u32(static_cast<std::uint32_t>(deep.size()));
  u32(0x4E4F534A);  // "JSON"
  glb += deep;
  expect_refused(test::run_cli("info " + dir.write("deep.glb", glb).string(), dir, 30), "deep.glb",
                 "JSON nests deeper than 256 levels");
}

TEST(Hostile, SegmentsThatOverlapAreRefused) {
  TempDir dir;
  // Segment 0 again after segment 1, no index: decode once wrote frames 0-4 twice
  // and reported "8 of 8 frames".
  const std::string file = (kFiles / "tmv_segments_overlap.tmv").string();
  expect_refused(test::run_cli("decode " + file + " -o " + (dir / "d").string(), dir, 30),
                 "tmv_segments_overlap.tmv", "which an earlier segment holds");
  EXPECT_FALSE(std::filesystem::exists(dir / "d"));
}

TEST(Hostile, ScanningPastRepeatedFalseMagicsIsLinear) {
  TempDir dir;
  // A header, then 8 MB of "TMSG" every 8 bytes with no valid segment: each
  // false magic once cost a 64 KB read (about 2 s per MB); now one pass.
  const std::string golden = slurp(std::filesystem::path(TEMPOMESH_TEST_STREAMS) / "golden_sphere.tmv");
  std::string bytes = golden.substr(0, 112);
  bytes.reserve(112 + (8u << 20));
  while (bytes.size() < 112 + (8u << 20)) bytes += "TMSGxxxx";
  const auto path = dir.write("magic.tmv", bytes);
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = test::run_cli("info " + path.string(), dir, 20);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("0 segments"), std::string::npos) << r.out;
  EXPECT_LT(seconds, 10.0);  // a bound two orders above today's time, below the old cost
}

// --- files that existed before the run ---

class HostileOutputs : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(
        test::run_cli("sample --frames 4 --faces 2000 --texture-size 32 -o " + (dir / "s").string(), dir)
            .code,
        0);
    frames = (dir / "s" / "frames").string();
  }
  TempDir dir;
  std::string frames;
};

TEST_F(HostileOutputs, AnOutputThatIsAnInputIsRefused) {
  const std::string frame0 = slurp(dir / "s/frames/00000.obj");
  // track into the input folder once deleted input frames (a bad frame made it clean up).
  expect_refused(test::run_cli("track " + frames + " -o " + frames + " -y", dir), frames,
                 "is the folder of the input sequence");
  expect_refused(test::run_cli("encode " + frames + " -o " + frames + "/00002.obj -y", dir), "00002.obj",
                 "is an input of this run");
  expect_refused(test::run_cli("remesh " + frames + "/00000.obj -o " + frames + "/00000.obj -y", dir),
                 "00000.obj", "is an input of this run");
  // Through a symbolic link, and a new file that the input folder would list.
  std::filesystem::create_symlink(dir / "s/frames/00001.obj", dir / "link.obj");
  expect_refused(
      test::run_cli("remesh " + frames + "/00001.obj -o " + (dir / "link.obj").string() + " -y", dir),
      "link.obj", "is an input of this run");
  expect_refused(test::run_cli("track " + frames + "/%05d.obj -o " + frames + " -y", dir), frames,
                 "is the folder of the input sequence");
  EXPECT_EQ(slurp(dir / "s/frames/00000.obj"), frame0);
  EXPECT_EQ(listing(dir / "s/frames").size(), 9u);  // 4 OBJ + 4 MTL + texture, nothing added
}

TEST_F(HostileOutputs, AFolderIsNotAStream) {
  std::filesystem::create_directories(dir / "empty");
  // encode once truncated and then removed an empty folder given as -o.
  expect_refused(test::run_cli("encode " + frames + " -o " + (dir / "empty").string() + " -y", dir), "empty",
                 "is a folder");
  EXPECT_TRUE(std::filesystem::is_directory(dir / "empty"));
}

TEST_F(HostileOutputs, ExistingOutputsNeedYesAndSurviveAFailedRun) {
  const auto tmv = dir / "old.tmv";
  std::ofstream(tmv) << "an older stream";
  // Not a terminal, no -y: refused before any work; -n: the same.
  expect_refused(test::run_cli("encode " + frames + " -o " + tmv.string(), dir), "old.tmv",
                 "exists; -y replaces it");
  expect_refused(test::run_cli("encode " + frames + " -o " + tmv.string() + " -n", dir), "old.tmv", "exists");
  // With -y but a frame that fails: the old stream is still there, whole.
  std::filesystem::copy(dir / "s/frames", dir / "bad");
  std::ofstream(dir / "bad/00002.obj") << "v 0 0 0\nf 1 1 1\n";
  const CliResult r = test::run_cli("encode " + (dir / "bad").string() + " -o " + tmv.string() + " -y", dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(slurp(tmv), "an older stream");
  EXPECT_EQ(listing(dir.path()),
            (std::vector<std::string>{"bad", "old.tmv", "s", "stderr.txt"}));  // no temporary left
  // With -y and good frames it is replaced.
  ASSERT_EQ(test::run_cli("encode " + frames + " -o " + tmv.string() + " -y", dir).code, 0);
  EXPECT_EQ(slurp(tmv).substr(1, 3), "TMV");
}

TEST_F(HostileOutputs, ADamagedStreamLeavesExistingFramesAlone) {
  const auto tmv = dir / "s.tmv";
  ASSERT_EQ(test::run_cli("encode " + frames + " -o " + tmv.string(), dir).code, 0);
  const auto out = dir / "frames_out";
  std::filesystem::create_directories(out);
  std::ofstream(out / "00000.obj") << "mine";
  std::ofstream(out / "notes.txt") << "also mine";
  // Cut the stream inside its second half: decoding fails part way.
  const std::string bytes = slurp(tmv);
  std::ofstream(dir / "cut.tmv", std::ios::binary) << bytes.substr(0, bytes.size() * 3 / 4);
  // decode once deleted the existing frames of the same names on failure.
  const CliResult r =
      test::run_cli("decode " + (dir / "cut.tmv").string() + " -o " + out.string() + " -y", dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(slurp(out / "00000.obj"), "mine");
  EXPECT_EQ(listing(out), (std::vector<std::string>{"00000.obj", "notes.txt"}));
  // A folder the failed run made is removed again; one that existed stays.
  EXPECT_EQ(test::run_cli("decode " + (dir / "cut.tmv").string() + " -o " + (dir / "new").string(), dir).code,
            1);
  EXPECT_FALSE(std::filesystem::exists(dir / "new"));
}

TEST_F(HostileOutputs, SkippingEveryDamagedSegmentIsAnError) {
  const auto tmv = dir / "s.tmv";
  // One frame: one segment; a flipped byte in its payload leaves nothing to decode.
  ASSERT_EQ(test::run_cli("encode " + frames + "/00000.obj -o " + tmv.string(), dir).code, 0);
  std::string bytes = slurp(tmv);
  bytes[200] = static_cast<char>(bytes[200] ^ 0x55);
  std::ofstream(dir / "bad.tmv", std::ios::binary) << bytes;
  // Once exited 0 having decoded nothing.
  const CliResult r = test::run_cli(
      "decode --skip-damaged " + (dir / "bad.tmv").string() + " -o " + (dir / "d").string(), dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("no frame decoded"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "d"));
}

TEST_F(HostileOutputs, OddArgumentsGetAMessageNotAnInternalError) {
  const auto tmv = dir / "s.tmv";
  ASSERT_EQ(test::run_cli("encode " + frames + " -o " + tmv.string(), dir).code, 0);
  // Each of these once ended in "internal error" (then exit 2, now 3). A frame range is part of
  // the command line: exit 2.
  expect_refused(test::run_cli("decode " + tmv.string() + " -o " + (dir / "d").string() +
                                   " --frames 99999999999999999999999",
                               dir),
                 "--frames 99999999999999999999999", "too large", 2);
  expect_refused(test::run_cli("eval --samples 1000 --ref " + frames + " --test " + frames +
                                   " --error-map '" + (dir / "%s%n.ply").string() + "'",
                               dir),
                 "%s%n.ply", "not a pattern for one frame number");
  expect_refused(
      test::run_cli("info --clip 99999999999999999999 " + (kFiles / "gltf_clip_of_1e9_seconds.gltf").string(),
                    dir),
      "gltf_clip_of_1e9_seconds.gltf", "no animation clip '99999999999999999999' (have: clip0)");
  // A file name that is not UTF-8 in a --json report: replaced, not refused (after the outputs were written).
  std::filesystem::create_directories(dir / "odd");
  std::filesystem::copy_file(dir / "s/frames/00000.obj", dir / "odd" / "fr\xff\xfeme.obj");
  const CliResult r = test::run_cli("info --json " + (dir / "odd").string(), dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("fr\xef\xbf\xbd\xef\xbf\xbdme.obj"), std::string::npos) << r.out;  // U+FFFD twice
}

TEST_F(HostileOutputs, NonsenseIsRefusedNotComputed) {
  const std::string out = " -o " + (dir / "x.tmv").string();
  // NaN passed every range check (NaN < 0 is false) and wrote NaN meshes. A bad value is a bad
  // command line: exit 2.
  for (const std::string option : {"--tolerance nan", "--fps NaN", "--max-error nan"})
    EXPECT_EQ(test::run_cli("encode " + frames + out + " " + option, dir).code, 2) << option;
  EXPECT_EQ(test::run_cli("sample --motion nan -o " + (dir / "m").string(), dir).code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "m"));
  // Out of memory before; now refused with the estimate.
  const std::string frame0 = frames + "/00000.obj";
  expect_refused(
      test::run_cli("remesh " + frame0 + " -o " + (dir / "r.ply").string() + " --target-vertices 100000000",
                    dir),
      "00000.obj", "would make about 1e+08 vertices");
  expect_refused(
      test::run_cli("remesh " + frame0 + " -o " + (dir / "r.ply").string() + " --target-edge 1e-6", dir),
      "00000.obj", "at most 5e+06");
  expect_refused(test::run_cli("eval --samples 200000000 --ref " + frame0 + " --test " + frame0, dir),
                 "00000.obj", "a comparison needs about 30 GB");
  // A frame in metres among frames in millimetres: encoded, exit 0, 5 % off before.
  std::filesystem::copy(dir / "s/frames", dir / "mixed");
  std::ifstream in(dir / "mixed/00002.obj");
  std::string line, scaled;
  while (std::getline(in, line)) {
    if (line.starts_with("v ")) {
      std::istringstream v(line.substr(2));
      double x = 0, y = 0, z = 0;
      v >> x >> y >> z;
      line =
          "v " + std::to_string(x / 1000) + " " + std::to_string(y / 1000) + " " + std::to_string(z / 1000);
    }
    scaled += line + "\n";
  }
  std::ofstream(dir / "mixed/00002.obj") << scaled;
  expect_refused(test::run_cli("encode " + (dir / "mixed").string() + out, dir), "00002.obj",
                 "did the units change");
  EXPECT_FALSE(std::filesystem::exists(dir / "x.tmv"));
}

// --- signals ---

/// Starts `tempomesh ARGS`, waits until a temporary of `output` exists, sends
/// `sig`, and returns the exit status (128 + signal expected).
int interrupt_when_staged(const std::string& args, const std::filesystem::path& output, int sig) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = std::string(TEMPOMESH_CLI) + " " + args + " >/dev/null 2>/dev/null </dev/null";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string prefix = "." + output.filename().string() + ".tmp-";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  bool staged = false;
  while (!staged && std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(output.parent_path(), ec))
      if (e.path().filename().string().starts_with(prefix)) staged = true;
    if (!staged) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(staged) << "no temporary of " << output << " appeared";
  kill(pid, sig);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

TEST_F(HostileOutputs, AnInterruptedEncodeLeavesTheOldStreamAndNoTemporary) {
  const auto tmv = dir / "out" / "old.tmv";
  std::filesystem::create_directories(tmv.parent_path());
  std::ofstream(tmv) << "an older stream";
  EXPECT_EQ(interrupt_when_staged("encode " + frames + " -o " + tmv.string() + " -y", tmv, SIGINT), 130);
  EXPECT_EQ(slurp(tmv), "an older stream");
  EXPECT_EQ(listing(tmv.parent_path()), std::vector<std::string>{"old.tmv"});
  EXPECT_EQ(interrupt_when_staged("encode " + frames + " -o " + tmv.string() + " -y", tmv, SIGTERM), 143);
  EXPECT_EQ(slurp(tmv), "an older stream");
  EXPECT_EQ(listing(tmv.parent_path()), std::vector<std::string>{"old.tmv"});
}

TEST_F(HostileOutputs, AnInterruptedTrackRemovesItsFramesAndTheFolderItMade) {
  const auto out = dir / "tracked";
  // Groups of two: the first group's frames are staged while the second is tracked.
  EXPECT_EQ(interrupt_when_staged("track --key-interval 2 " + frames + " -o " + out.string(),
                                  out / "00000.obj", SIGINT),
            130);
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(HostileOutputs, AWriteBeyondTheFileSizeLimitIsAnErrorNotASignal) {
  // SIGXFSZ once killed encode and left a partial stream; now the write fails.
  const std::string cmd = "sh -c 'ulimit -f 2; exec " + std::string(TEMPOMESH_CLI) + " encode " + frames +
                          " -o " + (dir / "cut.tmv").string() + "' 2>" + (dir / "err.txt").string();
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status)) << "killed by a signal";
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(slurp(dir / "err.txt").find("File too large"), std::string::npos) << slurp(dir / "err.txt");
  EXPECT_FALSE(std::filesystem::exists(dir / "cut.tmv"));
  for (const auto& name : listing(dir.path())) EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
}

}  // namespace
}  // namespace tempomesh
