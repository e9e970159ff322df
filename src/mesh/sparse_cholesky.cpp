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

// Below this many unknowns Eigen's simplicial LDL^T factors a mesh's matrix faster than
// CHOLMOD's supernodal LL^T (whose dense blocks are too small to pay for themselves):
// measured on the subdivided tentacle, 17k: 0.027 s against 0.077 s; 70k: 0.16 s
// against 0.27 s; 234k: 1.25 s against 0.99 s.
constexpr Eigen::Index kSupernodalFrom = 120'000;

struct SparseCholesky::Factor {
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> simplicial;
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> supernodal;
#endif
  bool uses_supernodal = false;
};

SparseCholesky::SparseCholesky(const SparseMatrix& matrix) : factor_(std::make_unique<Factor>()) {
  bool success = false;
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  factor_->uses_supernodal = matrix.rows() >= kSupernodalFrom;
  if (factor_->uses_supernodal) {
    use_huge_pages_for_cholmod();
    factor_->supernodal.compute(matrix);
    success = factor_->supernodal.info() == Eigen::Success;
  }
#endif
  if (!factor_->uses_supernodal) {
    factor_->simplicial.compute(matrix);
    success = factor_->simplicial.info() == Eigen::Success;
  }
  if (!success) throw std::runtime_error("the sparse system is not positive definite");
}

SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

Eigen::Index SparseCholesky::size() const { return factor_->simplicial.rows(); }

void SparseCholesky::solve_in_place(Eigen::MatrixXd& b) const {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  if (factor_->uses_supernodal) {
    b = factor_->supernodal.solve(b);
    return;
  }
#endif
  b = factor_->simplicial.solve(b);
}

std::string_view SparseCholesky::backend_name(Eigen::Index unknowns) {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  if (unknowns >= kSupernodalFrom) return "cholmod supernodal";
#endif
  (void)unknowns;
  return "eigen simplicial ldlt";
}

std::string SparseCholesky::backends() {
#ifdef PROBEDEFORM_HAVE_CHOLMOD
  return "eigen simplicial ldlt below " + std::to_string(kSupernodalFrom) + " unknowns, cholmod supernodal from there";
#else
  return "eigen simplicial ldlt";
#endif
}

}  // namespace probedeform::mesh
