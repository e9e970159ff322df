#pragma once
// A sparse symmetric positive definite factorisation: CHOLMOD's supernodal LL^T
// (SuiteSparse, through Eigen's CholmodSupport) for large systems where the build found
// it, Eigen's SimplicialLDLT for small ones (faster there) and without CHOLMOD. Factored
// once, then solved for as many right-hand sides as needed; the factor is never copied.
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/SparseCore>

namespace probedeform::mesh {

using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major

class SparseCholesky {
 public:
  // Factors `matrix` (symmetric positive definite; both triangles stored). Throws
  // std::runtime_error if it is not positive definite (numerically).
  explicit SparseCholesky(const SparseMatrix& matrix);
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;

  Eigen::Index size() const;
  // x = A^-1 b for every column of b, in place (b: size() rows, any columns).
  void solve_in_place(Eigen::MatrixXd& b) const;

  // "cholmod supernodal" or "eigen simplicial ldlt": which one factors a system of
  // `unknowns`, for --stats and benchmarks.
  static std::string_view backend_name(Eigen::Index unknowns);
  // Which back-end factors which sizes, in words.
  static std::string backends();

 private:
  struct Factor;
  std::unique_ptr<Factor> factor_;
};

}  // namespace probedeform::mesh
