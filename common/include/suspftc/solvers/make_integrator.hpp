#pragma once
// The integrator a scenario's solver options name (solver.kind): the methods behind the seam
// of integrate/integrator.hpp. Here, beside them, because picking one means knowing them all;
// this module is the only code that compiles against SUNDIALS (cvode_integrator.cpp).
#include <memory>

#include "suspftc/integrate/integrator.hpp"

namespace suspftc {

// Builds the integrator the options name (validated; throws std::invalid_argument naming the
// field); it refers to rhs, which must outlive it.
std::unique_ptr<Integrator> make_integrator(const OdeRhs& rhs, const SolverOptions& options);

}  // namespace suspftc
