#include "tempomesh/eval/plot.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/eval/detail/easy_font.h"

#include <fmt/format.h>
#include <stb_image_write.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

namespace tempomesh {
namespace {

using Color = std::array<std::uint8_t, 3>;
constexpr Color kBlack{0, 0, 0}, kGrey{200, 200, 200}, kDark{90, 90, 90};
const std::array<Color, 6> kPalette = {
    {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}, {255, 127, 14}, {148, 103, 189}, {140, 86, 75}}};

enum class Anchor { start, middle, end };

/// Drawing surface with two back ends: SVG text or an RGB raster written as PNG.
class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void line(double x0, double y0, double x1, double y1, Color c, double width) = 0;
  virtual void rect(double x, double y, double w, double h, Color c) = 0;
  /// Text with its baseline-ish centre line at y; `vertical` turns it 90 degrees counter-clockwise.
  virtual void text(double x, double y, const std::string& s, double size, Anchor a, Color c,
                    bool vertical = false) = 0;
  virtual void save(const std::filesystem::path& path) = 0;
};

std::string svg_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '&')
      o += "&amp;";
    else if (ch == '<')
      o += "&lt;";
    else if (ch == '>')
      o += "&gt;";
    else
      o += ch;
  }
  return o;
}

class SvgCanvas final : public Canvas {
 public:
  SvgCanvas(int w, int h) {
    out_ << fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
        "font-family=\"DejaVu Sans, Arial, sans-serif\">\n<rect width=\"100%\" height=\"100%\" "
        "fill=\"white\"/>\n",
        w, h, w, h);
  }
  void line(double x0, double y0, double x1, double y1, Color c, double width) override {
    out_ << fmt::format(
        "<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"{}\" "
        "stroke-width=\"{:.2f}\"/>\n",
        x0, y0, x1, y1, hex(c), width);
  }
  void rect(double x, double y, double w, double h, Color c) override {
    out_ << fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"/>\n",
                        x, y, w, h, hex(c));
  }
  void text(double x, double y, const std::string& s, double size, Anchor a, Color c,
            bool vertical) override {
    const char* anchor = a == Anchor::start ? "start" : (a == Anchor::middle ? "middle" : "end");
    out_ << fmt::format(
        "<text x=\"{:.2f}\" y=\"{:.2f}\" font-size=\"{:.1f}\" text-anchor=\"{}\" "
        "dominant-baseline=\"middle\" fill=\"{}\"{}>{}</text>\n",
        x, y, size, anchor, hex(c),
        vertical ? fmt::format(" transform=\"rotate(-90 {:.2f} {:.2f})\"", x, y) : std::string(),
        svg_escape(s));
  }
  void save(const std::filesystem::path& path) override {
    out_ << "</svg>\n";
    write_file_atomically(path, out_.str());
  }

 private:
  static std::string hex(Color c) { return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]); }
  std::ostringstream out_;
};

class PngCanvas final : public Canvas {
 public:
  PngCanvas(int w, int h)
      : w_(w), h_(h), px_(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 255) {}
  void line(double x0, double y0, double x1, double y1, Color c, double width) override {
    // Stamps a square brush along the segment.
    const double len = std::hypot(x1 - x0, y1 - y0);
    const int steps = std::max(1, static_cast<int>(std::ceil(len * 2)));
    const double r = std::max(0.5, width / 2);
    for (int i = 0; i <= steps; ++i) {
      const double t = static_cast<double>(i) / steps;
      fill(x0 + t * (x1 - x0) - r, y0 + t * (y1 - y0) - r, 2 * r, 2 * r, c);
    }
  }
  void rect(double x, double y, double w, double h, Color c) override { fill(x, y, w, h, c); }
  void text(double x, double y, const std::string& s, double size, Anchor a, Color c,
            bool vertical) override {
    const double k = size / 10.0;  // easy_font capitals are ~7 units high; size is the em
    const double w = detail::text_width(s) * k;
    const double shift = a == Anchor::start ? 0.0 : (a == Anchor::middle ? -w / 2 : -w);
    for (const detail::TextRect& q : detail::text_rects(s)) {
      const double qx0 = shift + q.x0 * k, qx1 = shift + q.x1 * k;
      const double qy0 = (q.y0 - 3.5) * k, qy1 = (q.y1 - 3.5) * k;  // centre on y
      if (vertical)
        fill(x + qy0, y - qx1, qy1 - qy0, qx1 - qx0, c);
      else
        fill(x + qx0, y + qy0, qx1 - qx0, qy1 - qy0, c);
    }
  }
  void save(const std::filesystem::path& path) override {
    std::string png;
    const auto append = [](void* context, void* data, int bytes) {
      static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                                 static_cast<std::size_t>(bytes));
    };
    if (stbi_write_png_to_func(append, &png, w_, h_, 3, px_.data(), w_ * 3)) {
      write_file_atomically(path, png);
    } else {
      throw IoError(fmt::format("{}: cannot write PNG", path.string()));
    }
  }

 private:
  void fill(double x, double y, double w, double h, Color c) {
    const int x0 = std::max(0, static_cast<int>(std::floor(x))),
              y0 = std::max(0, static_cast<int>(std::floor(y)));
    const int x1 = std::min(w_, static_cast<int>(std::ceil(x + w))),
              y1 = std::min(h_, static_cast<int>(std::ceil(y + h)));
    for (int j = y0; j < y1; ++j)
      for (int i = x0; i < x1; ++i) {
        std::uint8_t* p =
            &px_[(static_cast<std::size_t>(j) * static_cast<std::size_t>(w_) + static_cast<std::size_t>(i)) *
                 3];
        p[0] = c[0];
        p[1] = c[1];
        p[2] = c[2];
      }
  }
  int w_, h_;
  std::vector<std::uint8_t> px_;
};

std::unique_ptr<Canvas> make_canvas(const std::filesystem::path& path, int w, int h) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == ".svg") return std::make_unique<SvgCanvas>(w, h);
  if (ext == ".png") return std::make_unique<PngCanvas>(w, h);
  throw IoError(fmt::format("{}: pictures are written as .svg or .png", path.string()));
}

/// "Nice" tick positions covering [lo, hi] (1, 2 or 5 times a power of ten apart).
std::vector<double> ticks(double lo, double hi, int target = 6) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string tick_label(double v) { return fmt::format("{:.4g}", v); }

/// Plot area within the canvas and the data-to-pixel mapping.
struct Frame {
  double left = 90, right = 30, top = 50, bottom = 70;
  double w, h, x0, x1, y0, y1;
  Frame(int width, int height, double xa, double xb, double ya, double yb)
      : w(width), h(height), x0(xa), x1(xb), y0(ya), y1(yb) {}
  [[nodiscard]] double px(double x) const { return left + (x - x0) / (x1 - x0) * (w - left - right); }
  [[nodiscard]] double py(double y) const { return h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom); }
};

void draw_axes(Canvas& c, const Frame& f, const std::string& title, const std::string& xl,
               const std::string& yl) {
  for (double t : ticks(f.y0, f.y1)) {
    c.line(f.px(f.x0), f.py(t), f.px(f.x1), f.py(t), kGrey, 1);
    c.text(f.left - 8, f.py(t), tick_label(t), 13, Anchor::end, kDark);
  }
  for (double t : ticks(f.x0, f.x1)) {
    c.line(f.px(t), f.py(f.y0), f.px(t), f.py(f.y0) + 5, kBlack, 1);
    c.text(f.px(t), f.py(f.y0) + 18, tick_label(t), 13, Anchor::middle, kDark);
  }
  c.line(f.px(f.x0), f.py(f.y0), f.px(f.x1), f.py(f.y0), kBlack, 1.5);
  c.line(f.px(f.x0), f.py(f.y0), f.px(f.x0), f.py(f.y1), kBlack, 1.5);
  c.text(f.w / 2, 24, title, 18, Anchor::middle, kBlack);
  c.text((f.left + f.w - f.right) / 2, f.h - 22, xl, 15, Anchor::middle, kBlack);
  c.text(22, (f.top + f.h - f.bottom) / 2, yl, 15, Anchor::middle, kBlack, true);
}

}  // namespace

void write_histogram(const std::filesystem::path& path, const std::vector<double>& values,
                     const HistogramOptions& o) {
  if (values.empty()) throw MeshError(fmt::format("{}: no values to draw", path.string()));
  if (o.bins == 0) throw MeshError("histogram needs at least one bin");
  auto canvas = make_canvas(path, o.width, o.height);
  double range = o.range;
  if (!(range > 0)) {
    std::vector<double> a(values.size());
    std::transform(values.begin(), values.end(), a.begin(), [](double v) { return std::abs(v); });
    const std::size_t k =
        std::min(a.size() - 1, static_cast<std::size_t>(0.995 * static_cast<double>(a.size())));
    std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k), a.end());
    range = a[k] > 0 ? a[k] : 1.0;
  }
  std::vector<std::size_t> count(o.bins, 0);
  double sum = 0.0;
  for (double v : values) {
    sum += v;
    const double t = (v + range) / (2 * range);
    const auto b = static_cast<std::ptrdiff_t>(std::floor(t * static_cast<double>(o.bins)));
    count[static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(b, 0, static_cast<std::ptrdiff_t>(o.bins) - 1))]++;
  }
  const double peak = static_cast<double>(*std::max_element(count.begin(), count.end()));
  Frame f(o.width, o.height, -range, range, 0.0, peak * 1.08);
  draw_axes(*canvas, f, o.title, o.x_label, "count");
  const double bw = 2 * range / static_cast<double>(o.bins);
  for (std::size_t b = 0; b < o.bins; ++b) {
    const double x = -range + static_cast<double>(b) * bw;
    const double mid = x + bw / 2;
    const Color col = mid < 0 ? Color{60, 90, 220} : Color{220, 80, 60};
    canvas->rect(f.px(x) + 0.5, f.py(static_cast<double>(count[b])),
                 std::max(1.0, f.px(x + bw) - f.px(x) - 1.0), f.py(0) - f.py(static_cast<double>(count[b])),
                 col);
  }
  const double mean = sum / static_cast<double>(values.size());
  canvas->line(f.px(0), f.py(0), f.px(0), f.py(peak * 1.08), kBlack, 1);
  if (std::abs(mean) < range)
    canvas->line(f.px(mean), f.py(0), f.px(mean), f.py(peak * 1.08), Color{44, 160, 44}, 2);
  canvas->text(f.w - f.right - 5, f.top + 10, fmt::format("n = {}   mean = {:.4g}", values.size(), mean), 13,
               Anchor::end, Color{44, 120, 44});
  canvas->text(f.w - f.right - 5, f.top + 28,
               fmt::format("bins outside +-{:.4g} are clamped to the edges", range), 11, Anchor::end, kDark);
  canvas->save(path);
}

void write_plot(const std::filesystem::path& path, const std::vector<PlotSeries>& series,
                const PlotOptions& o) {
  std::size_t n = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const PlotSeries& s : series) {
    n = std::max(n, s.values.size());
    for (double v : s.values) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (n == 0 || !std::isfinite(lo)) throw MeshError(fmt::format("{}: no values to plot", path.string()));
  auto canvas = make_canvas(path, o.width, o.height);
  lo = std::min(lo, 0.0);
  if (hi <= lo) hi = lo + 1.0;
  Frame f(o.width, o.height, 0.0, std::max<double>(1.0, static_cast<double>(n - 1)), lo,
          hi + 0.08 * (hi - lo));
  // The legend in rows between the title and the plot area, never over a curve: entries left to
  // right from the plot's left edge, wrapping at its right one (the key frames' grey line too).
  struct Item {
    std::string name;
    Color colour;
    double stroke = 3.0;
    double x = 0.0;
    int row = 0;
  };
  std::vector<Item> items;
  for (std::size_t i = 0; i < series.size(); ++i)
    items.push_back({series[i].name, kPalette[i % kPalette.size()]});
  const bool keys =
      std::any_of(o.key_frames.begin(), o.key_frames.end(), [&](std::size_t k) { return k < n; });
  if (keys) items.push_back({"key frames", Color{150, 150, 150}, 1.0});
  constexpr double kLegendText = 13, kRow = 20, kSwatch = 25;
  double x = f.left;
  int row = 0;
  for (Item& it : items) {
    const double width = kSwatch + 6 + detail::text_width(it.name) * kLegendText / 10.0 + 22;
    if (x > f.left && x + width > f.w - f.right) {
      x = f.left;
      ++row;
    }
    it.x = x;
    it.row = row;
    x += width;
  }
  const int rows = items.empty() ? 0 : row + 1;
  f.top = 44 + kRow * rows + 10;
  draw_axes(*canvas, f, o.title, o.x_label, o.y_label);
  for (const Item& it : items) {
    const double ly = 44 + kRow * it.row + kRow / 2;
    canvas->line(it.x, ly, it.x + kSwatch, ly, it.colour, it.stroke);
    canvas->text(it.x + kSwatch + 6, ly, it.name, kLegendText, Anchor::start, kBlack);
  }
  for (std::size_t k : o.key_frames) {
    if (k < n)
      canvas->line(f.px(static_cast<double>(k)), f.py(f.y0), f.px(static_cast<double>(k)), f.py(f.y1),
                   Color{150, 150, 150}, 1);
  }
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Color col = kPalette[i % kPalette.size()];
    const auto& v = series[i].values;
    for (std::size_t j = 0; j + 1 < v.size(); ++j) {
      if (std::isfinite(v[j]) && std::isfinite(v[j + 1])) {
        canvas->line(f.px(static_cast<double>(j)), f.py(v[j]), f.px(static_cast<double>(j + 1)),
                     f.py(v[j + 1]), col, 2);
      }
    }
    if (v.size() == 1 && std::isfinite(v[0])) canvas->rect(f.px(0) - 3, f.py(v[0]) - 3, 6, 6, col);
  }
  canvas->save(path);
}

}  // namespace tempomesh
