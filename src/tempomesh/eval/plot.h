// Pictures of evaluation results: histograms and per-frame curves, as SVG or PNG.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `write_histogram`.
struct HistogramOptions {
  std::string title = "Signed distance";
  std::string x_label = "signed distance";  ///< Include the unit, e.g. "signed distance (mm)".
  std::size_t bins = 60;
  /// Values are binned over [-range, range]; 0 picks the 99.5th percentile of |value|.
  double range = 0.0;
  int width = 900, height = 520;  ///< Pixels (PNG) or user units (SVG).
};

/// Writes a histogram of `values` (counts per bin; a line marks zero and one
/// the mean) to `path`: `.svg` or `.png` by extension. Throws IoError otherwise.
void write_histogram(const std::filesystem::path& path, const std::vector<double>& values,
                     const HistogramOptions& options = {});

/// One named curve of a plot.
struct PlotSeries {
  std::string name;
  std::vector<double> values;  ///< One per frame.
};

/// Options for `write_plot`.
struct PlotOptions {
  std::string title = "Error per frame";
  std::string x_label = "frame";
  std::string y_label = "error";
  std::vector<std::size_t> key_frames;  ///< Frames marked by vertical lines.
  int width = 900, height = 520;
};

/// Writes curves over frame indices to `path` (`.svg` or `.png`), with axes,
/// ticks, labels and a legend.
void write_plot(const std::filesystem::path& path, const std::vector<PlotSeries>& series,
                const PlotOptions& options = {});

}  // namespace tempomesh
