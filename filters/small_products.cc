#include "filters/small_products.h"

namespace dclipse::filters::internal {

__attribute__((target_clones("avx2", "default"))) void SubtractOuterProduct(const double* c,
                                                                            Eigen::Index n,
                                                                            double* p,
                                                                            Eigen::Index ld) {
  for (Eigen::Index j = 0; j < n; ++j) {
    const double cj = c[j];
    double* column = p + j * ld;
    for (Eigen::Index i = 0; i < n; ++i) column[i] -= c[i] * cj;
  }
}

}  // namespace dclipse::filters::internal
