#pragma once
// CVODE (SUNDIALS 6.4), BDF with Newton iteration and a dense direct linear solver, owned by
// one RAII object: context, vectors, matrix, linear solver and solver memory are created in
// the constructor and released in reverse order. Every SUNDIALS return code is checked.
#include <memory>

#include "suspftc/integrate/integrator.hpp"

namespace suspftc {

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(const OdeRhs& rhs, const SolverOptions& options);
  ~CvodeIntegrator() override;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  void reset(double t0_s, const State& x0) override;
  AdvanceResult advance_to(double t_end_s, State& x) override;
  IntegratorStats stats() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace suspftc
