#include "tempomesh/track/smooth.h"

#include <algorithm>

namespace tempomesh {

void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit) {
  // Binomial weights over t-2..t+2, truncated at the group's ends; the key
  // (t = 0) is a sample but is not moved.
  static constexpr double kWeight[5] = {1, 4, 6, 4, 1};
  const std::size_t n = frames.size();
  if (n < 2) return;
  auto at = [&](std::size_t t) -> const std::vector<Vec3>& { return t == 0 ? key : frames[t - 1]; };
  std::vector<std::vector<Vec3>> out(n);
  for (std::size_t t = 1; t <= n; ++t) {
    const std::vector<Vec3>& self = at(t);
    std::vector<Vec3>& o = out[t - 1];
    o.resize(self.size());
    for (std::size_t v = 0; v < self.size(); ++v) {
      Vec3 sum = Vec3::Zero();
      double wsum = 0.0;
      for (int k = -2; k <= 2; ++k) {
        const long s = static_cast<long>(t) + k;
        if (s < 0 || s > static_cast<long>(n)) continue;
        const double w = kWeight[k + 2];
        sum += w * at(static_cast<std::size_t>(s))[v];
        wsum += w;
      }
      const Vec3 offset = sum / wsum - self[v];
      const Vec3& nv = normals[t - 1][v];
      const double across = offset.dot(nv);
      o[v] = self[v] + offset - (across - std::clamp(across, -normal_limit, normal_limit)) * nv;
    }
  }
  frames.swap(out);
}

}  // namespace tempomesh
