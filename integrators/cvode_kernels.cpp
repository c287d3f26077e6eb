#include "quadsim/integrators/cvode_kernels.hpp"

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <utility>
#include <vector>

namespace quadsim::cvode_kernels {
namespace {

// ---- N_Vector operations (docs/performance.md §6): the element-wise definitions of
// SUNDIALS' vector interface, z_i = f(x_i, y_i). Outputs may alias inputs: every loop
// reads element i before writing it. Sums run in index order, as a sequential loop
// must without reassociation, so the norms equal those of SUNDIALS' serial vector.

double* data(N_Vector v) { return NV_DATA_S(v); }
sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

// z_i = f(i) for every element: the loop all element-wise operations share.
template <class F>
void each(N_Vector z, F f) {
  double* zd = data(z);
  const sunindextype n = length(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = f(i);
}

// z = a x + b y; with b = +-a as a (x +- y), one rounding fewer, which is also how
// SUNDIALS' serial vector computes those (for a = +-1 both forms are exact: the same).
void linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  if (b == a)
    each(z, [&](sunindextype i) { return a * (xd[i] + yd[i]); });
  else if (b == -a)
    each(z, [&](sunindextype i) { return a * (xd[i] - yd[i]); });
  else
    each(z, [&](sunindextype i) { return a * xd[i] + b * yd[i]; });
}

void constant(realtype c, N_Vector z) {
  each(z, [c](sunindextype) { return c; });
}
void product(N_Vector x, N_Vector y, N_Vector z) {
  each(z, [xd = data(x), yd = data(y)](sunindextype i) { return xd[i] * yd[i]; });
}
void quotient(N_Vector x, N_Vector y, N_Vector z) {
  each(z, [xd = data(x), yd = data(y)](sunindextype i) { return xd[i] / yd[i]; });
}
void scale(realtype c, N_Vector x, N_Vector z) {
  each(z, [c, xd = data(x)](sunindextype i) { return c * xd[i]; });
}
void absolute(N_Vector x, N_Vector z) {
  each(z, [xd = data(x)](sunindextype i) { return std::abs(xd[i]); });
}
void inverse(N_Vector x, N_Vector z) {
  each(z, [xd = data(x)](sunindextype i) { return 1.0 / xd[i]; });
}
void add_constant(N_Vector x, realtype b, N_Vector z) {
  each(z, [b, xd = data(x)](sunindextype i) { return xd[i] + b; });
}

realtype weighted_square_sum(N_Vector x, N_Vector w) {
  const double *xd = data(x), *wd = data(w);
  const sunindextype n = length(x);
  double sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

realtype weighted_rms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum(x, w) / static_cast<double>(length(x)));
}

// ---- Dense SUNMatrix operations: column-major M x N data.

SUNMatrix matrix_clone(SUNMatrix a) {
  SUNMatrix b = SUNDenseMatrix(SM_ROWS_D(a), SM_COLUMNS_D(a), a->sunctx);
  if (b != nullptr) use_fast_matrix_operations(b);
  return b;
}

int matrix_copy(SUNMatrix a, SUNMatrix b) {
  if (SM_ROWS_D(a) != SM_ROWS_D(b) || SM_COLUMNS_D(a) != SM_COLUMNS_D(b)) return SUNMAT_ILL_INPUT;
  std::memcpy(SM_DATA_D(b), SM_DATA_D(a), sizeof(double) * static_cast<std::size_t>(SM_LDATA_D(a)));
  return SUNMAT_SUCCESS;
}

// A = c A + I.
int matrix_scale_add_identity(realtype c, SUNMatrix a) {
  const sunindextype rows = SM_ROWS_D(a), cols = SM_COLUMNS_D(a);
  double* d = SM_DATA_D(a);
  for (sunindextype j = 0; j < cols; ++j) {
    double* column = d + j * rows;
    for (sunindextype i = 0; i < rows; ++i) column[i] *= c;
    if (j < rows) column[j] += 1.0;
  }
  return SUNMAT_SUCCESS;
}

// ---- The dense LU solver: Gaussian elimination with partial pivoting, column by column,
// on the matrix in place (as SUNDIALS' dense solver does, so that CVODE, which rebuilds
// the Newton matrix before every setup, sees the same behaviour). The arithmetic is that
// of the classic column-oriented algorithm, in the same order as SUNDIALS' dense solver,
// so that the factors and solutions are the same to the last bit (tested against it):
//   for each column k: the pivot row l is the first row i >= k of largest |a_ik|; rows k
//   and l are swapped across the whole matrix; the column below the diagonal is scaled by
//   1 / a_kk (the multipliers); every later column j has a_kj times it subtracted;
//   solve: b permuted by the recorded swaps in order, L y = b forward by columns (unit
//   diagonal), U x = y backward by columns, each x_k divided by a_kk first.

struct LuContent {
  explicit LuContent(sunindextype n) : n(n), pivots(static_cast<std::size_t>(n)) {}
  sunindextype n;
  std::vector<sunindextype> pivots;
  sunindextype last_flag = SUNLS_SUCCESS;
};

LuContent& content(SUNLinearSolver s) { return *static_cast<LuContent*>(s->content); }

// Returns 0, or k + 1 when column k has no non-zero pivot (the matrix is singular).
sunindextype factor(double* a, sunindextype n, sunindextype* pivots) {
  for (sunindextype k = 0; k < n; ++k) {
    double* col_k = a + k * n;
    sunindextype l = k;
    for (sunindextype i = k + 1; i < n; ++i)
      if (std::abs(col_k[i]) > std::abs(col_k[l])) l = i;
    pivots[k] = l;
    if (col_k[l] == 0.0) return k + 1;
    if (l != k)
      for (sunindextype j = 0; j < n; ++j) std::swap(a[j * n + l], a[j * n + k]);
    const double reciprocal = 1.0 / col_k[k];
    for (sunindextype i = k + 1; i < n; ++i) col_k[i] *= reciprocal;
    for (sunindextype j = k + 1; j < n; ++j) {
      double* col_j = a + j * n;
      const double a_kj = col_j[k];
      if (a_kj == 0.0) continue;
      for (sunindextype i = k + 1; i < n; ++i) col_j[i] -= a_kj * col_k[i];
    }
  }
  return 0;
}

void substitute(const double* a, sunindextype n, const sunindextype* pivots, double* b) {
  for (sunindextype k = 0; k < n; ++k)
    if (pivots[k] != k) std::swap(b[k], b[pivots[k]]);
  for (sunindextype k = 0; k + 1 < n; ++k) {
    const double* col_k = a + k * n;
    const double b_k = b[k];
    for (sunindextype i = k + 1; i < n; ++i) b[i] -= col_k[i] * b_k;
  }
  for (sunindextype k = n - 1; k > 0; --k) {
    const double* col_k = a + k * n;
    b[k] /= col_k[k];
    const double b_k = b[k];
    for (sunindextype i = 0; i < k; ++i) b[i] -= col_k[i] * b_k;
  }
  b[0] /= a[0];
}

SUNLinearSolver_Type lu_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID lu_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int lu_initialize(SUNLinearSolver s) {
  content(s).last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

bool square_dense(SUNMatrix a, sunindextype n) {
  return SUNMatGetID(a) == SUNMATRIX_DENSE && SM_ROWS_D(a) == n && SM_COLUMNS_D(a) == n;
}

int lu_setup(SUNLinearSolver s, SUNMatrix a) {
  LuContent& c = content(s);
  if (!square_dense(a, c.n)) {
    c.last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  // A zero pivot: positive, so that CVODE treats it as recoverable (a smaller step).
  c.last_flag = factor(SM_DATA_D(a), c.n, c.pivots.data());
  return c.last_flag > 0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

int lu_solve(SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, realtype) {
  LuContent& c = content(s);
  if (!square_dense(a, c.n) || length(x) != c.n || length(b) != c.n) {
    c.last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  double* xd = data(x);
  if (xd != data(b)) std::copy(data(b), data(b) + c.n, xd);
  substitute(SM_DATA_D(a), c.n, c.pivots.data(), xd);
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

sunindextype lu_last_flag(SUNLinearSolver s) { return content(s).last_flag; }

int lu_space(SUNLinearSolver s, long* real_words, long* integer_words) {
  *real_words = 0;  // the factors are kept in the matrix
  *integer_words = static_cast<long>(content(s).n);
  return SUNLS_SUCCESS;
}

int lu_free(SUNLinearSolver s) {
  if (s == nullptr) return SUNLS_SUCCESS;
  delete static_cast<LuContent*>(s->content);
  s->content = nullptr;
  SUNLinSolFreeEmpty(s);
  return SUNLS_SUCCESS;
}

}  // namespace

void use_fast_vector_operations(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linear_sum;
  ops->nvconst = constant;
  ops->nvprod = product;
  ops->nvdiv = quotient;
  ops->nvscale = scale;
  ops->nvabs = absolute;
  ops->nvinv = inverse;
  ops->nvaddconst = add_constant;
  ops->nvwrmsnorm = weighted_rms_norm;
  ops->nvwsqrsumlocal = weighted_square_sum;
}

void use_fast_matrix_operations(SUNMatrix a) {
  a->ops->copy = matrix_copy;
  a->ops->scaleaddi = matrix_scale_add_identity;
  a->ops->clone = matrix_clone;  // CVODE keeps the Jacobian in a clone (and copies from it)
}

SUNLinearSolver make_dense_lu_solver(SUNContext context, sunindextype n) {
  SUNLinearSolver s = SUNLinSolNewEmpty(context);
  if (s == nullptr) return nullptr;
  try {
    s->content = new LuContent(n);
  } catch (const std::bad_alloc&) {
    SUNLinSolFreeEmpty(s);
    return nullptr;
  }
  s->ops->gettype = lu_type;
  s->ops->getid = lu_id;
  s->ops->initialize = lu_initialize;
  s->ops->setup = lu_setup;
  s->ops->solve = lu_solve;
  s->ops->lastflag = lu_last_flag;
  s->ops->space = lu_space;
  s->ops->free = lu_free;
  return s;
}

}  // namespace quadsim::cvode_kernels
