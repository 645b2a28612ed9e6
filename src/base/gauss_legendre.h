// Gauss-Legendre quadrature on [-1, 1]: the synthetic scenes' reference
// (synth.cpp) and the integral of a filter without a closed form (filters.cpp).
#pragma once
#include <cmath>
#include <cstddef>
#include <vector>

namespace pbrtfilm {

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) : x(size_t(n)), w(size_t(n)) {
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < n; ++i) {
      double z = std::cos(pi * (i + 0.75) / (n + 0.5)), pp = 0;
      for (int it = 0; it < 100; ++it) {
        double p1 = 1, p2 = 0;
        for (int j = 1; j <= n; ++j) {
          const double p3 = p2;
          p2 = p1;
          p1 = ((2 * j - 1) * z * p2 - (j - 1) * p3) / j;
        }
        pp = n * (z * p1 - p2) / (z * z - 1);
        const double dz = p1 / pp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[size_t(i)] = z;
      w[size_t(i)] = 2 / ((1 - z * z) * pp * pp);
    }
  }
};

}  // namespace pbrtfilm
