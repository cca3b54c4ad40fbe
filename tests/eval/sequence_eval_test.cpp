#include "tempomesh/eval/sequence_eval.h"

#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tempomesh {
namespace {

Mesh moved(Mesh m, const Vec3& d) {
  for (Vec3& p : m.positions) p += d;
  return m;
}

/// Three frames of a sphere; the test frames are the reference moved by 0, 0.02, 0.01 along x.
class SequenceEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Mesh sphere = test::icosphere(3);
    const double shift[3] = {0.0, 0.02, 0.01};
    std::filesystem::create_directories(dir_ / "ref");
    std::filesystem::create_directories(dir_ / "test");
    for (int i = 0; i < 3; ++i) {
      const std::string name = std::to_string(i) + ".ply";
      write_mesh(dir_ / ("ref/" + name), sphere);
      write_mesh(dir_ / ("test/" + name), moved(sphere, Vec3(shift[i], 0, 0)));
    }
  }
  test::TempDir dir_;
};

TEST_F(SequenceEvalTest, PerFrameFiguresAndTheWorstFrame) {
  const Sequence ref = Sequence::open((dir_ / "ref").string()),
                 test = Sequence::open((dir_ / "test").string());
  CompareOptions o;
  o.sampling.count = 20000;
  std::size_t calls = 0;
  const SequenceEvaluation e = evaluate_sequence(
      ref, test, nullptr, o, [&](const FrameEvaluation& f, const Comparison& c, const Mesh& t, const Image*) {
        EXPECT_EQ(f.frame, calls++);
        EXPECT_EQ(c.c2m.distances.size(), t.positions.size());  // the per-vertex distances reach the sink
      });
  ASSERT_EQ(e.frames.size(), 3u);
  EXPECT_EQ(calls, 3u);
  EXPECT_EQ(e.frames[0].c2m.max_abs, 0.0);
  EXPECT_FALSE(std::isfinite(e.frames[0].d1->psnr));  // identical frames: infinite PSNR, left out of the mean
  EXPECT_EQ(e.c2m_max_abs.frames, 3u);
  EXPECT_EQ(e.c2m_max_abs.worst_frame, 1u);
  EXPECT_NEAR(e.c2m_max_abs.worst, 0.02, 2e-3);
  EXPECT_NEAR(e.hausdorff.worst, 0.02, 2e-3);
  EXPECT_EQ(e.d1_psnr.frames, 2u);
  EXPECT_EQ(e.d1_psnr.worst_frame, 1u);  // the lowest PSNR: the largest shift
  EXPECT_LT(e.d1_psnr.worst, e.frames[2].d1->psnr);
  EXPECT_NEAR(e.d1_psnr.mean, 0.5 * (e.frames[1].d1->psnr + e.frames[2].d1->psnr), 1e-9);
  EXPECT_EQ(e.correspondence_mean.frames, 0u);  // no ground truth
  EXPECT_DOUBLE_EQ(e.ref_diagonal_frame0, e.frames[0].ref_diagonal);
  EXPECT_NE(e.frames[2].test.find("2.ply"), std::string::npos);
  // The lag check: by default beyond 0.1 % of the diagonal (0.0035 for this sphere), which every
  // vertex of the moved frames is on the sides the shift moved out of the surface.
  EXPECT_NEAR(e.frames[0].lag_bound, 1e-3 * e.frames[0].ref_diagonal, 1e-12);
  EXPECT_EQ(e.frames[0].lagging, 0.0);
  EXPECT_GT(e.frames[1].lagging, 0.5);
  EXPECT_LT(e.frames[1].lagging, 1.0);
  EXPECT_GT(e.frames[1].lagging, e.frames[2].lagging);
  EXPECT_EQ(e.lagging.worst_frame, 1u);
  EXPECT_EQ(e.lagging_frames, 2u);
  EXPECT_LE(e.frames[1].c2m.p999_abs, e.frames[1].c2m.max_abs);
  EXPECT_NEAR(e.c2m_p999_abs.worst, 0.02, 2e-3);
  o.lag_bound = 0.05;  // beyond every shift
  EXPECT_EQ(evaluate_sequence(ref, test, nullptr, o).lagging_frames, 0u);
  // The ground truth: the reference itself, vertex for vertex.
  const SequenceEvaluation g = evaluate_sequence(ref, test, &ref, o);
  EXPECT_EQ(g.correspondence_mean.frames, 3u);
  EXPECT_NEAR(g.correspondence_mean.worst, 0.02, 1e-6);  // PLY stores float32
  EXPECT_EQ(g.correspondence_mean.worst_frame, 1u);
}

TEST_F(SequenceEvalTest, SequencesOfDifferentLengthsAreRefused) {
  const Sequence ref = Sequence::open((dir_ / "ref").string());
  const Sequence one = Sequence::open((dir_ / "test/0.ply").string());
  try {
    evaluate_sequence(ref, one);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has 3 frames but"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0.ply has 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tempomesh
