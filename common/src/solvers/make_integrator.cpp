#include "suspftc/solvers/make_integrator.hpp"

#include "suspftc/solvers/cvode_integrator.hpp"
#include "suspftc/solvers/explicit_rk.hpp"

namespace suspftc {

std::unique_ptr<Integrator> make_integrator(const OdeRhs& rhs, const SolverOptions& options) {
  validate(options);
  switch (options.kind) {
    case IntegratorKind::kCvode:
      return std::make_unique<CvodeIntegrator>(rhs, options);
    case IntegratorKind::kRk4:
      return std::make_unique<ExplicitRkIntegrator>(rhs, options, classic_rk4());
    case IntegratorKind::kDopri5:
      return std::make_unique<ExplicitRkIntegrator>(rhs, options, dormand_prince_54());
    case IntegratorKind::kBs32:
      break;
  }
  return std::make_unique<ExplicitRkIntegrator>(rhs, options, bogacki_shampine_32());
}

}  // namespace suspftc
