#include "tempomesh/spatial/point_tree.h"

#include "tempomesh/core/error.h"

#include <nanoflann.hpp>

namespace tempomesh {
namespace {

/// nanoflann's view of a vector of points (by reference).
struct PointCloudAdaptor {
  const std::vector<Vec3>& points;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return points.size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                                   PointCloudAdaptor, 3, std::size_t>;

}  // namespace

struct PointTree::Impl {
  explicit Impl(const std::vector<Vec3>& points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
  PointCloudAdaptor adaptor;
  KdTree tree;
};

PointTree::PointTree(const std::vector<Vec3>& points) : impl_(std::make_unique<Impl>(points)) {}
PointTree::~PointTree() = default;

PointTree::Nearest PointTree::nearest(const Vec3& p) const {
  if (impl_->adaptor.points.empty()) throw MeshError("point tree: nearest point of an empty set");
  Nearest n;
  impl_->tree.knnSearch(p.data(), 1, &n.index, &n.squared_distance);
  return n;
}

std::size_t PointTree::size() const { return impl_->adaptor.points.size(); }

}  // namespace tempomesh
