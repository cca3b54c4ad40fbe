#include "support/expect.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

namespace tempomesh {
namespace {

using test::expect_read_error;

TEST(Off, RoundTrip) {
  test::TempDir dir;
  const Mesh m = test::icosphere(1, 2.5);
  write_mesh(dir / "s.off", m);
  const Mesh r = read_mesh(dir / "s.off");
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.faces, m.faces);
}

TEST(Off, CommentsPolygonsFaceColoursAndVariants) {
  test::TempDir dir;
  const Mesh m =
      read_mesh(dir.write("q.off", "OFF\n# a quad\n4 1 4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n"));
  EXPECT_EQ(m.faces.size(), 2u);
  const Mesh c =
      read_mesh(dir.write("c.off", "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n"));
  ASSERT_EQ(c.colors.size(), 3u);
  EXPECT_EQ(c.colors[1], (Rgb{0, 255, 0}));
  const Mesh n =
      read_mesh(dir.write("n.off", "NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"));
  EXPECT_EQ(n.normals.size(), 3u);
}

TEST(Off, BadInput) {
  test::TempDir dir;
  expect_read_error(dir.write("h.off", "OBJ\n"), {"h.off", "not an OFF"});
  expect_read_error(dir.write("idx.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                    {"idx.off", "line 6", "out of range"});
  expect_read_error(dir.write("neg.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
                    {"neg.off", "out of range"});
  expect_read_error(dir.write("two.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
                    {"two.off", "2 vertices"});
  expect_read_error(dir.write("trunc.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"),
                    {"trunc.off", "more than the file holds"});
  expect_read_error(dir.write("trunc2.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                    {"trunc2.off", "end of file"});
  expect_read_error(dir.write("nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
                    {"nan.off", "line 4", "non-finite"});
  expect_read_error(dir.write("huge.off", "OFF\n99999999999 1 0\n"),
                    {"huge.off", "more than the file holds"});
  expect_read_error(dir.write("empty.off", "OFF\n0 0 0\n"), {"empty.off", "bad counts"});
}

}  // namespace
}  // namespace tempomesh
