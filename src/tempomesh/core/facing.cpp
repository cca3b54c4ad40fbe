#include "tempomesh/core/facing.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace tempomesh {

namespace {

/// Area-weighted sums of the face centroids in one height band, in the horizontal plane.
struct Band {
  double weight = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  std::size_t faces = 0;
  void add(const Eigen::Vector2d& p, double w) {
    weight += w;
    sum += w * p;
    second += w * p * p.transpose();
    ++faces;
  }
  [[nodiscard]] Eigen::Vector2d mean() const { return sum / weight; }
  [[nodiscard]] Eigen::Matrix2d covariance() const {
    const Eigen::Vector2d m = mean();
    return second / weight - m * m.transpose();
  }
};

}  // namespace

FrontEstimate estimate_front(const Mesh& mesh, const FrontOptions& options) {
  FrontEstimate out;
  const Vec3 up = options.up.normalized();
  // A horizontal frame: e1, e2 at right angles to up, e2 x e1 = up when up is +Y (e1 = +Z).
  const Vec3 helper = std::abs(up.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 e1 = (helper - helper.dot(up) * up).normalized();
  const Vec3 e2 = up.cross(e1);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Vec3& p : mesh.positions) {
    lo = std::min(lo, p.dot(up));
    hi = std::max(hi, p.dot(up));
  }
  const double height = hi - lo;
  if (mesh.faces.empty() || !(height > 0.0)) return out;
  // The bands' face centroids, horizontal, and their heights.
  struct Sample {
    Eigen::Vector2d p;
    double h, area;
  };
  std::vector<Sample> samples;
  samples.reserve(mesh.faces.size());
  Band torso;
  for (const Tri& f : mesh.faces) {
    const Vec3& a = mesh.positions[f[0]];
    const Vec3& b = mesh.positions[f[1]];
    const Vec3& c = mesh.positions[f[2]];
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (!(area > 0.0)) continue;
    const Vec3 centroid = (a + b + c) / 3.0;
    const double h = (centroid.dot(up) - lo) / height;
    const Eigen::Vector2d p(centroid.dot(e1), centroid.dot(e2));
    if (h >= options.torso_from && h <= options.torso_to) torso.add(p, area);
    if (h <= options.shins_to) samples.push_back({p, h, area});
  }
  constexpr std::size_t kFewest = 8;
  if (torso.faces < kFewest) return out;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(torso.covariance());
  const Eigen::Vector2d& eigen = solver.eigenvalues();  // ascending
  // As deep as wide: no axis (a 5 % difference of spread at least).
  if (!(eigen(0) < 0.95 * eigen(1))) return out;
  Eigen::Vector2d axis = solver.eigenvectors().col(0);
  const Eigen::Vector2d side = solver.eigenvectors().col(1);
  // Each foot against its own shin (a lifted leg's shin would pull a shared mean by half a
  // stride): the two sides of the torso's middle, across.
  const double middle = torso.mean().dot(side);
  double reach = 0.0;
  int feet_found = 0;
  for (const double sign : {-1.0, 1.0}) {
    Band feet, shins;
    for (const Sample& s : samples) {
      if (sign * (s.p.dot(side) - middle) <= 0.0) continue;
      if (s.h <= options.feet_to) feet.add(s.p, s.area);
      if (s.h >= options.shins_from) shins.add(s.p, s.area);
    }
    if (feet.faces < kFewest || shins.faces < kFewest) continue;
    reach += (feet.mean() - shins.mean()).dot(axis);
    ++feet_found;
  }
  if (feet_found == 0) return out;
  reach /= feet_found;
  if (!(std::abs(reach) > 1e-6 * height)) return out;  // feet straight under the shins: no sign
  if (reach < 0.0) axis = -axis;
  out.front = (axis(0) * e1 + axis(1) * e2).normalized();
  out.confidence = std::abs(reach) / height;
  out.found = true;
  return out;
}

}  // namespace tempomesh
