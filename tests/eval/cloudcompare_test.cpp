// Our C2M against CloudCompare's on real pairs from ../shared/data: signed mean
// and standard deviation must agree within 1 % (or 1e-4 of the reference's
// bounding-box diagonal, whichever is larger). Skips when CloudCompare or the
// data is absent (scripts/setup.sh installs Debian's cloudcompare).
#include "support/shapes.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/error_map.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"

#include "support/data.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

using test::data_dir;

bool have_cloudcompare() { return std::system("command -v CloudCompare >/dev/null 2>&1") == 0; }

/// Runs CloudCompare's C2M (test cloud = vertices of `test`, against mesh `ref`) and
/// returns the mean and standard deviation it prints.
std::array<double, 2> cloudcompare_c2m(const fs::path& test, const fs::path& ref, const test::TempDir& dir) {
  const fs::path log = dir / "cc.log";
  const std::string cmd = "cd '" + dir.path().string() +
                          "' && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -AUTO_SAVE OFF -O '" +
                          test.string() + "' -O '" + ref.string() + "' -c2m_dist > '" + log.string() +
                          "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // "[ComputeDistances] Mean distance = 13.831643 / std deviation = 8.912110"
  const std::string mean_key = "Mean distance = ", std_key = "std deviation = ";
  const std::size_t a = text.rfind(mean_key), b = text.rfind(std_key);
  if (a == std::string::npos || b == std::string::npos || b < a) {
    ADD_FAILURE() << "no C2M figures in CloudCompare's output:\n" << text;
    return {0, 0};
  }
  return {std::stod(text.substr(a + mean_key.size())), std::stod(text.substr(b + std_key.size()))};
}

struct Pair {
  const char* name;
  fs::path test, ref;
};

void check_pair(const Pair& p, const test::TempDir& dir) {
  SCOPED_TRACE(p.name);
  const Mesh test = read_mesh(p.test), ref = read_mesh(p.ref);
  const CloudToMesh ours = cloud_to_mesh(test.positions, TriangleBvh(ref));
  const auto [cc_mean, cc_std] = cloudcompare_c2m(p.test, p.ref, dir);
  const double floor = 1e-4 * bounding_box(ref).diagonal();
  EXPECT_NEAR(ours.stats.mean, cc_mean, std::max(0.01 * std::abs(cc_mean), floor));
  EXPECT_NEAR(ours.stats.stddev, cc_std, std::max(0.01 * cc_std, floor));
  std::printf("[ %s ] ours mean %.6g std %.6g | CloudCompare mean %.6g std %.6g\n", p.name, ours.stats.mean,
              ours.stats.stddev, cc_mean, cc_std);
}

TEST(CloudCompareAgreement, ToscaCatPoses) {
  const fs::path cat = data_dir() / "tosca_cat_kernelmatching";
  if (!fs::exists(cat)) GTEST_SKIP() << "data not found: " << cat;
  if (!have_cloudcompare()) GTEST_SKIP() << "CloudCompare is not installed (apt-get install cloudcompare)";
  test::TempDir dir;
  check_pair({"cat6 vs cat0", cat / "cat6.off", cat / "cat0.off"}, dir);
  check_pair({"cat0_5k (remeshed) vs cat0", cat / "cat0_5k.off", cat / "cat0.off"}, dir);
  check_pair({"cat0 vs cat0_5k (remeshed)", cat / "cat0.off", cat / "cat0_5k.off"}, dir);
}

TEST(CloudCompareAgreement, LiamFrames) {
  const fs::path liam = data_dir() / "liam_volumetric_uvol/geometry_draco";
  if (!fs::exists(liam)) GTEST_SKIP() << "data not found: " << liam;
  if (!have_cloudcompare()) GTEST_SKIP() << "CloudCompare is not installed (apt-get install cloudcompare)";
  test::TempDir dir;
  // CloudCompare does not read Draco: both get the same frames as PLY.
  for (const char* f : {"00000", "00010", "00120", "00125"})
    write_mesh(dir / (std::string(f) + ".ply"), read_mesh(liam / (std::string(f) + ".drc")));
  check_pair({"Liam 10 vs 0", dir / "00010.ply", dir / "00000.ply"}, dir);
  check_pair({"Liam 125 vs 120 (re-meshed block)", dir / "00125.ply", dir / "00120.ply"}, dir);
}

TEST(CloudCompareAgreement, CraneFrames) {
  const fs::path tar = data_dir() / "vlasic2008_crane/crane.tar.xz";
  if (!fs::exists(tar)) GTEST_SKIP() << "data not found: " << tar;
  if (!have_cloudcompare()) GTEST_SKIP() << "CloudCompare is not installed (apt-get install cloudcompare)";
  test::TempDir dir;
  const std::string cmd = "tar -xJf '" + tar.string() + "' -C '" + dir.path().string() +
                          "' crane/mesh_0000.obj crane/mesh_0030.obj";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  check_pair({"crane 30 vs 0", dir / "crane/mesh_0030.obj", dir / "crane/mesh_0000.obj"}, dir);
}

TEST(CloudCompareAgreement, LoadsTheErrorMapsScalarField) {
  // The error map as eval writes it: CloudCompare must see the signed distance as a scalar
  // field named signed_distance, per vertex, with the values written.
  if (!have_cloudcompare()) GTEST_SKIP() << "CloudCompare is not installed (apt-get install cloudcompare)";
  test::TempDir dir;
  const Mesh m = test::icosphere(2, 10.0);
  std::vector<double> d(m.positions.size());
  for (std::size_t v = 0; v < d.size(); ++v) d[v] = 0.01 * (static_cast<double>(v) - 80.0);
  write_error_map(dir / "map.ply", m, d, 1.0);
  const std::string cmd =
      "cd '" + dir.path().string() +
      "' && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -AUTO_SAVE OFF -O map.ply "
      "-EXTRACT_VERTICES -C_EXPORT_FMT ASC -ADD_HEADER -SAVE_CLOUDS FILE out.asc > cc.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::read_text(dir / "cc.log");
  std::ifstream in(dir / "out.asc");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "//X Y Z R G B signed_distance") << test::read_text(dir / "cc.log");
  std::size_t rows = 0;
  for (double x, y, z, r, g, b, sd; in >> x >> y >> z >> r >> g >> b >> sd; ++rows) {
    ASSERT_LT(rows, d.size());
    EXPECT_NEAR(sd, d[rows], 1e-6) << rows;  // CloudCompare keeps the vertex order
    EXPECT_NEAR(x, m.positions[rows].x(), 1e-4) << rows;
  }
  EXPECT_EQ(rows, d.size());
}

}  // namespace
}  // namespace tempomesh
