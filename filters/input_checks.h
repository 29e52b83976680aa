// Argument checks shared by the process models and preintegrators (their
// vectors' finiteness: lie::RequireFinite). Each throws
// std::invalid_argument with a message "<where>: <what> ..." naming the
// offending argument and its value.
#ifndef DCLIPSE_FILTERS_INPUT_CHECKS_H_
#define DCLIPSE_FILTERS_INPUT_CHECKS_H_

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace dclipse::filters::internal {

// dt must be finite and strictly positive.
inline void CheckTimeStep(double dt, const char* where) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    std::ostringstream message;
    message << where << ": time step dt must be finite and > 0, got " << dt;
    throw std::invalid_argument(message.str());
  }
}

// A standard deviation, density or rate: finite and >= 0.
inline void CheckNonNegative(double value, const char* where, const char* what) {
  if (!std::isfinite(value) || value < 0.0) {
    std::ostringstream message;
    message << where << ": " << what << " must be finite and >= 0, got " << value;
    throw std::invalid_argument(message.str());
  }
}

}  // namespace dclipse::filters::internal

#endif  // DCLIPSE_FILTERS_INPUT_CHECKS_H_
