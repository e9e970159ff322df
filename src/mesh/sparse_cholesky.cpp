#include "mesh/sparse_cholesky.hpp"

#include <stdexcept>

#ifdef PROBEDEFORM_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#else
#include <Eigen/SparseCholesky>
#endif

namespace probedeform::mesh {

struct SparseCholesky::Factor {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  // Supernodal LL^T: CHOLMOD's fastest path for the meshes' sparsity.
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> solver;
#else
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> solver;
#endif
};

SparseCholesky::SparseCholesky(const SparseMatrix& matrix) : factor_(std::make_unique<Factor>()) {
  factor_->solver.compute(matrix);
  if (factor_->solver.info() != Eigen::Success) {
    throw std::runtime_error("the sparse system is not positive definite");
  }
}

SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

Eigen::Index SparseCholesky::size() const { return factor_->solver.rows(); }

void SparseCholesky::solve_in_place(Eigen::MatrixXd& b) const {
  b = factor_->solver.solve(b);
}

std::string_view SparseCholesky::backend_name() {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  return "cholmod supernodal";
#else
  return "eigen simplicial ldlt";
#endif
}

}  // namespace probedeform::mesh
