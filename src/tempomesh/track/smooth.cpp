#include "tempomesh/track/smooth.h"

#include <algorithm>

namespace tempomesh {

void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit) {
  // Binomial weights over t-2..t+2, truncated at the group's ends; the key (t = 0) is a sample
  // but is not moved. The value is the weighted least-squares line's through the window's
  // samples, at t: inside the group the weighted mean (the window is symmetric), at its ends,
  // where the window reaches one way only, the mean corrected by the line's slope, so that a
  // moving part is not held back by a share of its speed (the sample's swinging hand at a
  // group's last frame: 12 mm at 5 000 faces).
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
      double wsum = 0.0, ksum = 0.0;
      for (int k = -2; k <= 2; ++k) {
        const long s = static_cast<long>(t) + k;
        if (s < 0 || s > static_cast<long>(n)) continue;
        const double w = kWeight[k + 2];
        sum += w * at(static_cast<std::size_t>(s))[v];
        wsum += w;
        ksum += w * k;
      }
      Vec3 value = sum / wsum;
      const double kmean = ksum / wsum;
      if (kmean != 0.0) {
        Vec3 slope = Vec3::Zero();
        double kk = 0.0;
        for (int k = -2; k <= 2; ++k) {
          const long s = static_cast<long>(t) + k;
          if (s < 0 || s > static_cast<long>(n)) continue;
          const double w = kWeight[k + 2], dk = k - kmean;
          slope += w * dk * (at(static_cast<std::size_t>(s))[v] - value);
          kk += w * dk * dk;
        }
        value -= kmean * (slope / kk);
      }
      const Vec3 offset = value - self[v];
      const Vec3& nv = normals[t - 1][v];
      const double across = offset.dot(nv);
      o[v] = self[v] + offset - (across - std::clamp(across, -normal_limit, normal_limit)) * nv;
    }
  }
  frames.swap(out);
}

}  // namespace tempomesh
