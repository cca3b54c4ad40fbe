#include "tempomesh/spatial/distance.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"

#include <algorithm>
#include <cmath>

namespace tempomesh {

DistanceStats distance_stats(const std::vector<double>& distances) {
  DistanceStats s;
  s.count = distances.size();
  if (distances.empty()) return s;
  double sum = 0.0, sum_abs = 0.0, sum_sq = 0.0;
  for (double x : distances) {
    sum += x;
    sum_abs += std::abs(x);
    sum_sq += x * x;
    s.max_abs = std::max(s.max_abs, std::abs(x));
  }
  const double n = static_cast<double>(distances.size());
  s.mean = sum / n;
  s.mean_abs = sum_abs / n;
  s.rms = std::sqrt(sum_sq / n);
  // Two-pass variance: exact even when the mean is large against the spread.
  double var = 0.0;
  for (double x : distances) var += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(var / n);
  s.p999_abs = percentile_abs(distances, 0.999);
  return s;
}

double percentile_abs(const std::vector<double>& distances, double q) {
  if (distances.empty()) return 0.0;
  std::vector<double> magnitude(distances.size());
  for (std::size_t i = 0; i < distances.size(); ++i) magnitude[i] = std::abs(distances[i]);
  const double n = static_cast<double>(distances.size());
  const auto rank = static_cast<std::size_t>(std::clamp(std::ceil(q * n), 1.0, n)) - 1;
  std::nth_element(magnitude.begin(), magnitude.begin() + static_cast<std::ptrdiff_t>(rank), magnitude.end());
  return magnitude[rank];
}

double share_beyond(const std::vector<double>& distances, double bound) {
  if (distances.empty()) return 0.0;
  std::size_t n = 0;
  for (double x : distances) n += std::abs(x) > bound;
  return static_cast<double>(n) / static_cast<double>(distances.size());
}

CloudToMesh cloud_to_mesh(const std::vector<Vec3>& points, const TriangleBvh& reference, SignRule rule) {
  if (reference.face_count() == 0) throw MeshError("cloud-to-mesh distance: the reference has no faces");
  CloudToMesh r;
  r.distances.resize(points.size());
  parallel_for(points.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const ClosestPoint c = reference.closest(points[i]);
      r.distances[i] = (rule == SignRule::nearest_face ? c.face_sign : c.sign) * c.distance;
    }
  });
  r.stats = distance_stats(r.distances);
  return r;
}

}  // namespace tempomesh
