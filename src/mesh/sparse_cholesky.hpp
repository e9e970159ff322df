#pragma once
// A sparse symmetric positive definite factorisation, AMD-ordered: where the build found
// CHOLMOD (SuiteSparse, through Eigen's CholmodSupport), its simplicial LDL^T, and its
// supernodal LL^T for very large systems; Eigen's SimplicialLDLT without it. Factored
// once, then solved for as many right-hand sides as needed; a matrix with the same
// pattern is refactored over the same symbolic analysis. The factor is never copied.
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

  // Factors `matrix` anew, which must have the pattern of the one this was built with
  // (only its values differ): the ordering and symbolic analysis are kept. Throws
  // std::runtime_error if it is not positive definite (the factor is then unusable),
  // std::invalid_argument if its size differs.
  void refactor(const SparseMatrix& matrix);

  Eigen::Index size() const;
  // x = A^-1 b for every column of b, in place (b: size() rows, any columns).
  void solve_in_place(Eigen::MatrixXd& b) const;

  // "cholmod simplicial ldlt", "cholmod supernodal" or "eigen simplicial ldlt": which one factors a system of
  // `unknowns`, for --stats and benchmarks.
  static std::string_view backend_name(Eigen::Index unknowns);
  // Which back-end factors which sizes, in words.
  static std::string backends();

 private:
  struct Factor;
  std::unique_ptr<Factor> factor_;
};

}  // namespace probedeform::mesh
