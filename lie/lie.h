// All Lie groups of dclipse::lie. Every group G is a struct of static
// functions over Eigen fixed-size types with the same API:
//
//   G::kDof, G::Element, G::Tangent, G::Jacobian, G::Algebra
//   Identity, Inverse, Compose, Exp, Log, Hat, Vee, Adjoint,
//   Jr, JrInv, Jl, JlInv, Plus, Minus, Project, Random(rng)
//
// with right perturbation, Plus(X, xi) = X Exp(xi), Minus(Y, X) = Log(X^-1 Y),
// Jr(xi) = Jl(-xi), and X Exp(xi) X^-1 = Exp(Adjoint(X) xi).
#ifndef DCLIPSE_LIE_LIE_H_
#define DCLIPSE_LIE_LIE_H_

#include "lie/euclidean.h"
#include "lie/se2.h"
#include "lie/sek3.h"
#include "lie/so2.h"
#include "lie/so3.h"

#endif  // DCLIPSE_LIE_LIE_H_
