// A nanoflann k-d tree over a vector of points (header-only; for the stages
// that need nearest points: eval's D1/D2, deform's reverse pairs).
#pragma once

#include "tempomesh/core/mesh.h"

#include <nanoflann.hpp>

#include <vector>

namespace tempomesh::detail {

/// nanoflann adaptor over a vector of points (kept by reference).
struct PointCloudAdaptor {
  const std::vector<Vec3>& points;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return points.size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using PointKdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                        PointCloudAdaptor, 3, std::size_t>;

}  // namespace tempomesh::detail
