#include "mesh/sparse_cholesky.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#ifdef PROBEDEFORM_HAVE_CHOLMOD
#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include <Eigen/CholmodSupport>
#endif
#include <Eigen/SparseCholesky>

namespace probedeform::mesh {

#ifdef PROBEDEFORM_HAVE_CHOLMOD
namespace {

// CHOLMOD's memory through transparent huge pages. Its factor of a 200k-vertex mesh is
// over 100 MB, and on virtual machines each 4 KiB page fault costs microseconds: with 2 MiB
// pages the precompute takes about half the time. SuiteSparse lets a program replace its
// malloc family (SuiteSparse_config); free gets only the pointer, so every block starts
// with a header saying how large it is.
constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kHeader = 16;  // keeps malloc's 16-byte alignment

struct BlockHeader {
  std::size_t bytes;
  std::size_t huge;
};
static_assert(sizeof(BlockHeader) <= kHeader);

void* huge_page_malloc(std::size_t bytes) {
  const std::size_t total = bytes + kHeader;
  const bool huge = total >= kHugePage;
  const std::size_t rounded = huge ? (total + kHugePage - 1) / kHugePage * kHugePage : total;
  void* block = huge ? std::aligned_alloc(kHugePage, rounded) : std::malloc(total);
  if (block == nullptr) return nullptr;
  if (huge) ::madvise(block, rounded, MADV_HUGEPAGE);  // advice only
  *static_cast<BlockHeader*>(block) = {bytes, huge};
  return static_cast<char*>(block) + kHeader;
}

void huge_page_free(void* pointer) {
  if (pointer != nullptr) std::free(static_cast<char*>(pointer) - kHeader);
}

void* huge_page_calloc(std::size_t count, std::size_t size) {
  if (size != 0 && count > SIZE_MAX / size) return nullptr;
  void* pointer = huge_page_malloc(count * size);
  if (pointer != nullptr) std::memset(pointer, 0, count * size);
  return pointer;
}

void* huge_page_realloc(void* pointer, std::size_t bytes) {
  if (pointer == nullptr) return huge_page_malloc(bytes);
  const auto* header = reinterpret_cast<const BlockHeader*>(static_cast<char*>(pointer) - kHeader);
  void* moved = huge_page_malloc(bytes);
  if (moved == nullptr) return nullptr;
  std::memcpy(moved, pointer, std::min(bytes, header->bytes));
  huge_page_free(pointer);
  return moved;
}

// Before the first cholmod_start, once: CHOLMOD must free with what it allocated with.
void use_huge_pages_for_cholmod() {
  static std::once_flag once;
  std::call_once(once, [] {
    SuiteSparse_config.malloc_func = huge_page_malloc;
    SuiteSparse_config.calloc_func = huge_page_calloc;
    SuiteSparse_config.realloc_func = huge_page_realloc;
    SuiteSparse_config.free_func = huge_page_free;
  });
}

}  // namespace
#endif

// CHOLMOD factors a mesh's matrix faster than Eigen's SimplicialLDLT at every size we
// measured, with the same AMD ordering: by the same LDL^T up to about 300k unknowns
// (CPU seconds on Debian's CGAL meshes: armadillo, 26k, 0.038 against 0.046;
// refined_elephant, 44k, 0.083 against 0.105; its Loop subdivision, 178k, 0.74 against
// 1.16), where its supernodal LL^T was no faster (0.76-0.99 s at 178k with OpenBLAS) and
// slower below (0.075 s at 26k). From there on, where the dense blocks pay for
// themselves, the supernodal one.
constexpr Eigen::Index kSupernodalFrom = 300'000;

struct SparseCholesky::Factor {
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> eigen;
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  Eigen::CholmodSimplicialLDLT<SparseMatrix, Eigen::Lower> simplicial;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> supernodal;
#endif
  enum class Kind { Eigen, Simplicial, Supernodal } kind = Kind::Eigen;
  Eigen::Index rows = 0;

  // Numeric factorisation of `matrix` over the symbolic analysis done already.
  bool factorize(const SparseMatrix& matrix) {
    switch (kind) {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
      case Kind::Simplicial:
        simplicial.factorize(matrix);
        return simplicial.info() == Eigen::Success;
      case Kind::Supernodal:
        supernodal.factorize(matrix);
        return supernodal.info() == Eigen::Success;
#endif
      default:
        eigen.factorize(matrix);
        return eigen.info() == Eigen::Success;
    }
  }
};

SparseCholesky::SparseCholesky(const SparseMatrix& matrix) : factor_(std::make_unique<Factor>()) {
  Factor& f = *factor_;
  f.rows = matrix.rows();
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  use_huge_pages_for_cholmod();
  f.kind = matrix.rows() >= kSupernodalFrom ? Factor::Kind::Supernodal : Factor::Kind::Simplicial;
  if (f.kind == Factor::Kind::Supernodal) {
    f.supernodal.analyzePattern(matrix);
  } else {
    f.simplicial.analyzePattern(matrix);
  }
#else
  f.eigen.analyzePattern(matrix);
#endif
  if (!f.factorize(matrix)) throw std::runtime_error("the sparse system is not positive definite");
}

SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

void SparseCholesky::refactor(const SparseMatrix& matrix) {
  if (matrix.rows() != factor_->rows || matrix.cols() != factor_->rows) {
    throw std::invalid_argument("SparseCholesky::refactor: the matrix has another size");
  }
  if (!factor_->factorize(matrix)) throw std::runtime_error("the sparse system is not positive definite");
}

Eigen::Index SparseCholesky::size() const { return factor_->rows; }

void SparseCholesky::solve_in_place(Eigen::MatrixXd& b) const {
  switch (factor_->kind) {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
    case Factor::Kind::Simplicial:
      b = factor_->simplicial.solve(b);
      return;
    case Factor::Kind::Supernodal:
      b = factor_->supernodal.solve(b);
      return;
#endif
    default:
      b = factor_->eigen.solve(b);
  }
}

std::string_view SparseCholesky::backend_name(Eigen::Index unknowns) {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  return unknowns >= kSupernodalFrom ? "cholmod supernodal" : "cholmod simplicial ldlt";
#else
  (void)unknowns;
  return "eigen simplicial ldlt";
#endif
}

std::string SparseCholesky::backends() {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  return "cholmod simplicial ldlt below " + std::to_string(kSupernodalFrom) +
         " unknowns, cholmod supernodal from there";
#else
  return "eigen simplicial ldlt";
#endif
}

}  // namespace probedeform::mesh
