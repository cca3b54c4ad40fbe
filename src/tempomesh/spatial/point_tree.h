// Nearest-point queries on a point set through a k-d tree (nanoflann, kept
// out of the header): the D1/D2 metrics' nearest samples, the deformation's
// reverse pairs.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstddef>
#include <memory>
#include <vector>

namespace tempomesh {

/// A k-d tree over `points` (leaves of at most 10 points). Keeps a reference
/// to the points: they must outlive the tree and not change while it exists.
class PointTree {
 public:
  explicit PointTree(const std::vector<Vec3>& points);
  ~PointTree();
  PointTree(const PointTree&) = delete;
  PointTree& operator=(const PointTree&) = delete;

  /// The point nearest to `p` (the tree must not be empty). Thread-safe.
  struct Nearest {
    std::size_t index = 0;          ///< Into the points given to the constructor.
    double squared_distance = 0.0;  ///< Squared Euclidean distance to `p`.
  };
  [[nodiscard]] Nearest nearest(const Vec3& p) const;
  [[nodiscard]] std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
