// manif's SE2d behind the API lie_benchmark times, for a side-by-side run
// (the lie_manif_benchmark target, built only with
// -DDCLIPSE_MANIF_INCLUDE_DIR=<manif>/include). Random draws the same
// elements as lie::SE2::Random from the same generator, so both libraries see
// the same inputs. manif orders its tangent [x, y, theta]; dclipse [phi, x, y].
#ifndef DCLIPSE_BENCHMARKS_MANIF_SE2_H_
#define DCLIPSE_BENCHMARKS_MANIF_SE2_H_

#include <manif/SE2.h>

#include "lie/se2.h"

namespace dclipse::benchmarks {

struct ManifSE2 {
  using Element = manif::SE2d;
  using Tangent = manif::SE2Tangentd;

  static Element Exp(const Tangent& xi) { return xi.exp(); }
  static Tangent Log(const Element& x) { return x.log(); }
  static Element::Jacobian Jr(const Tangent& xi) { return xi.rjac(); }
  static Element::Jacobian JrInv(const Tangent& xi) { return xi.rjacinv(); }
  static Element::Jacobian Adjoint(const Element& x) { return x.adj(); }
  static Element Compose(const Element& a, const Element& b) { return a.compose(b); }

  template <class Rng>
  static Element Random(Rng& rng) {
    const lie::SE2::Element x = lie::SE2::Random(rng);
    return Element(x(0, 2), x(1, 2), x(0, 0), x(1, 0));
  }
};

}  // namespace dclipse::benchmarks

#endif  // DCLIPSE_BENCHMARKS_MANIF_SE2_H_
