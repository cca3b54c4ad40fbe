#include "tempomesh/eval/plot.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/eval/error_map.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <stb_image.h>

#include <algorithm>
#include <fstream>

namespace tempomesh {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ErrorMap, ColourRamp) {
  EXPECT_EQ(error_color(0.0, 1.0), (Rgb{0, 200, 0}));
  EXPECT_EQ(error_color(1.0, 1.0), (Rgb{230, 0, 0}));
  EXPECT_EQ(error_color(5.0, 1.0), (Rgb{230, 0, 0}));  // saturates
  EXPECT_EQ(error_color(-1.0, 1.0), (Rgb{0, 0, 255}));
  EXPECT_EQ(error_color(0.5, 1.0), (Rgb{255, 230, 0}));
}

TEST(ErrorMap, WritesColouredPly) {
  test::TempDir dir;
  const Mesh m = test::cube();
  std::vector<double> d(8, 0.0);
  d[3] = 2.0;
  d[4] = -2.0;
  write_error_map(dir / "map.ply", m, d, 1.0);
  const Mesh r = read_mesh(dir / "map.ply");
  ASSERT_EQ(r.colors.size(), 8u);
  EXPECT_EQ(r.colors[3], (Rgb{230, 0, 0}));
  EXPECT_EQ(r.colors[4], (Rgb{0, 0, 255}));
  EXPECT_EQ(r.colors[0], (Rgb{0, 200, 0}));
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_THROW(write_error_map(dir / "bad.ply", m, {1.0}, 1.0), MeshError);
  // The distances themselves ride along as the vertex properties `quality` and
  // `scalar_signed_distance`: after x, y, z (floats) and red, green, blue (uchars), two floats.
  const std::vector<FileContent> files = format_error_map(dir / "map.ply", m, d, 1.0);
  ASSERT_EQ(files.size(), 1u);
  const std::string& bytes = files[0].bytes;
  const std::size_t body = bytes.find("end_header\n");
  ASSERT_NE(body, std::string::npos);
  const std::string header = bytes.substr(0, body);
  EXPECT_LT(header.find("property uchar blue"), header.find("property float quality")) << header;
  EXPECT_LT(header.find("property float quality"), header.find("property float scalar_signed_distance"))
      << header;
  EXPECT_LT(header.find("property float scalar_signed_distance"), header.find("element face")) << header;
  for (std::size_t v = 0; v < 8; ++v) {
    float q[2] = {0, 0};
    std::memcpy(q, bytes.data() + body + 11 + v * 23 + 15, sizeof q);
    EXPECT_EQ(q[0], static_cast<float>(d[v])) << v;
    EXPECT_EQ(q[1], static_cast<float>(d[v])) << v;
  }
}

TEST(Plot, HistogramSvgHasAxesAndLabels) {
  test::TempDir dir;
  std::vector<double> v;
  for (int i = -500; i <= 500; ++i) v.push_back(0.001 * i);
  HistogramOptions o;
  o.x_label = "signed distance (mm)";
  o.bins = 20;
  write_histogram(dir / "h.svg", v, o);
  const std::string svg = slurp(dir / "h.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("signed distance (mm)"), std::string::npos);
  EXPECT_NE(svg.find(">count<"), std::string::npos);
  EXPECT_NE(svg.find("n = 1001"), std::string::npos);
  // One bar per bin (plus the background rectangle).
  std::size_t rects = 0;
  for (std::size_t p = svg.find("<rect"); p != std::string::npos; p = svg.find("<rect", p + 1)) ++rects;
  EXPECT_EQ(rects, 21u);
}

TEST(Plot, PngIsARealImage) {
  test::TempDir dir;
  PlotOptions o;
  o.width = 640;
  o.height = 400;
  o.key_frames = {0, 5};
  write_plot(dir / "p.png", {{"a", {1, 2, 3, 2, 1, 0.5, 1}}, {"b", {0.1, 0.2, 0.1, 0.3, 0.2, 0.1, 0.0}}}, o);
  int w = 0, h = 0, n = 0;
  unsigned char* img = stbi_load((dir / "p.png").c_str(), &w, &h, &n, 3);
  ASSERT_NE(img, nullptr);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 400);
  // Some pixels carry the first series' colour (31, 119, 180), most are white.
  std::size_t blue = 0, white = 0;
  for (int i = 0; i < w * h; ++i) {
    const unsigned char* p = img + 3 * i;
    blue += p[0] == 31 && p[1] == 119 && p[2] == 180;
    white += p[0] == 255 && p[1] == 255 && p[2] == 255;
  }
  stbi_image_free(img);
  EXPECT_GT(blue, 300u);
  EXPECT_GT(white, static_cast<std::size_t>(w * h) / 2);
}

/// The values of attribute `name` (e.g. `y1`) of the SVG elements `<tag ...>` that contain `has`.
std::vector<double> svg_attributes(const std::string& svg, const std::string& tag, const std::string& has,
                                   const std::string& name) {
  std::vector<double> out;
  for (std::size_t p = svg.find("<" + tag + " "); p != std::string::npos;
       p = svg.find("<" + tag + " ", p + 1)) {
    const std::string element = svg.substr(p, svg.find('\n', p) - p);
    if (element.find(has) == std::string::npos) continue;
    const std::size_t at = element.find(" " + name + "=\"");
    if (at != std::string::npos) out.push_back(std::stod(element.substr(at + name.size() + 3)));
  }
  return out;
}

TEST(Plot, TheLegendNeverCoversTheCurves) {
  // Curves through the whole height, the top included (the demo's frames 45-58 lay under the
  // old legend box in the top-right corner): the legend sits above the plot area.
  test::TempDir dir;
  std::vector<double> up, flat;
  for (int i = 0; i < 60; ++i) {
    up.push_back(i);
    flat.push_back(59.0);
  }
  PlotOptions o;
  o.key_frames = {0, 30};
  const std::vector<PlotSeries> series = {{"C2M mean |d|", up},
                                          {"C2M std", flat},
                                          {"surface RMS", up},
                                          {"correspondence mean", flat},
                                          {"a fifth, long series name", up}};
  write_plot(dir / "p.svg", series, o);
  const std::string svg = slurp(dir / "p.svg");
  std::vector<double> data = svg_attributes(svg, "line", "stroke-width=\"2.00\"", "y1");
  const std::vector<double> y2 = svg_attributes(svg, "line", "stroke-width=\"2.00\"", "y2");
  data.insert(data.end(), y2.begin(), y2.end());
  ASSERT_EQ(data.size(), 2u * 5 * 59);
  const double top = *std::min_element(data.begin(), data.end());
  double lowest_legend = 0;
  for (const PlotSeries& p : series) {
    const std::vector<double> y = svg_attributes(svg, "text", ">" + p.name + "<", "y");
    ASSERT_EQ(y.size(), 1u) << p.name;
    EXPECT_LT(y[0] + 8, top) << p.name;  // the text's half height above the highest curve
    lowest_legend = std::max(lowest_legend, y[0]);
  }
  EXPECT_EQ(svg_attributes(svg, "text", ">key frames<", "y").size(), 1u);
  // Five entries and the key frames do not fit one row of a 900-wide plot: two rows.
  EXPECT_GT(lowest_legend, 44 + 20.0);
  // Without key frames in range, no key-frame entry.
  o.key_frames = {100};
  write_plot(dir / "q.svg", series, o);
  EXPECT_TRUE(svg_attributes(slurp(dir / "q.svg"), "text", ">key frames<", "y").empty());
}

TEST(Plot, BadInput) {
  test::TempDir dir;
  EXPECT_THROW(write_plot(dir / "p.gif", {{"a", {1, 2}}}), IoError);
  EXPECT_THROW(write_plot(dir / "p.svg", {}), MeshError);
  EXPECT_THROW(write_histogram(dir / "h.svg", {}), MeshError);
  EXPECT_THROW(write_histogram(dir / "no/such/dir/h.svg", {1.0}), IoError);
}

}  // namespace
}  // namespace tempomesh
