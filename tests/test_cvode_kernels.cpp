// integrators/cvode_kernels.hpp against SUNDIALS' own serial vector, dense matrix and
// dense linear solver (docs/performance.md §6): the same results, bit for bit, on random
// data, and the same report of a singular matrix.

#include <gtest/gtest.h>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "quadsim/integrators/cvode_kernels.hpp"

namespace quadsim::cvode_kernels {
namespace {

bool same_bits(const double* a, const double* b, sunindextype n) {
  return std::memcmp(a, b, sizeof(double) * static_cast<std::size_t>(n)) == 0;
}

class CvodeKernelsTest : public ::testing::Test {
 protected:
  CvodeKernelsTest() { SUNContext_Create(nullptr, &context_); }
  ~CvodeKernelsTest() override {
    for (N_Vector v : vectors_) N_VDestroy(v);
    for (SUNMatrix m : matrices_) SUNMatDestroy(m);
    SUNContext_Free(&context_);
  }
  N_Vector vector(sunindextype n, bool fast) {
    N_Vector v = N_VNew_Serial(n, context_);
    if (fast) use_fast_vector_operations(v);
    vectors_.push_back(v);
    return v;
  }
  SUNMatrix matrix(sunindextype n, bool fast) {
    SUNMatrix m = SUNDenseMatrix(n, n, context_);
    if (fast) use_fast_matrix_operations(m);
    matrices_.push_back(m);
    return m;
  }
  void fill(N_Vector v, double low, double high) {
    std::uniform_real_distribution<double> u(low, high);
    for (sunindextype i = 0; i < NV_LENGTH_S(v); ++i) NV_Ith_S(v, i) = u(random_);
  }
  void fill(SUNMatrix m) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (sunindextype k = 0; k < SM_LDATA_D(m); ++k) SM_DATA_D(m)[k] = u(random_);
  }
  void copy(N_Vector from, N_Vector to) {
    std::memcpy(NV_DATA_S(to), NV_DATA_S(from), sizeof(double) * static_cast<std::size_t>(NV_LENGTH_S(from)));
  }

  SUNContext context_ = nullptr;
  std::mt19937_64 random_{20261215};
  std::vector<N_Vector> vectors_;
  std::vector<SUNMatrix> matrices_;
};

// Every replaced operation gives SUNDIALS' result, N_VLinearSum for every kind of
// coefficient pair (+-1, b = +-a, zero, general).
TEST_F(CvodeKernelsTest, VectorOperationsGiveSundialsResultsBitForBit) {
  for (const sunindextype n : {1, 3, 16, 17}) {
    SCOPED_TRACE(n);
    N_Vector x = vector(n, false), y = vector(n, false), z = vector(n, false);
    N_Vector fx = vector(n, true), fy = vector(n, true), fz = vector(n, true);
    fill(x, -2.0, 2.0);
    fill(y, 0.5, 3.0);  // no zero divisors
    copy(x, fx);
    copy(y, fy);
    const auto expect_same = [&](const char* what) {
      EXPECT_TRUE(same_bits(NV_DATA_S(z), NV_DATA_S(fz), n)) << what;
    };
    for (const auto& [a, b] : {std::pair{1.0, 1.0}, {1.0, -1.0}, {-1.0, 1.0}, {0.3, 1.0}, {1.0, -0.7},
                               {-1.0, 0.25}, {0.3, -0.7}, {2.5, 0.0}, {0.3, 0.3}, {0.3, -0.3}, {-1.0, -1.0}}) {
      N_VLinearSum(a, x, b, y, z);
      N_VLinearSum(a, fx, b, fy, fz);
      expect_same("N_VLinearSum");
    }
    // In place (z aliases y), as CVODE calls it for y += a x.
    copy(y, z);
    copy(y, fz);
    N_VLinearSum(0.37, x, 1.0, z, z);
    N_VLinearSum(0.37, fx, 1.0, fz, fz);
    expect_same("N_VLinearSum in place");
    for (const double c : {1.0, -1.0, 0.0, 1.7e-3}) {
      N_VScale(c, x, z);
      N_VScale(c, fx, fz);
      expect_same("N_VScale");
    }
    N_VConst(4.2, z);
    N_VConst(4.2, fz);
    expect_same("N_VConst");
    N_VProd(x, y, z);
    N_VProd(fx, fy, fz);
    expect_same("N_VProd");
    N_VDiv(x, y, z);
    N_VDiv(fx, fy, fz);
    expect_same("N_VDiv");
    N_VAbs(x, z);
    N_VAbs(fx, fz);
    expect_same("N_VAbs");
    N_VInv(y, z);
    N_VInv(fy, fz);
    expect_same("N_VInv");
    N_VAddConst(x, 1e-8, z);
    N_VAddConst(fx, 1e-8, fz);
    expect_same("N_VAddConst");
    EXPECT_EQ(N_VWrmsNorm(x, y), N_VWrmsNorm(fx, fy));
    EXPECT_EQ(N_VWSqrSumLocal(x, y), N_VWSqrSumLocal(fx, fy));
    // The operations travel with clones (CVODE allocates its vectors as clones).
    N_Vector clone = N_VClone(fx);
    EXPECT_EQ(clone->ops->nvlinearsum, fx->ops->nvlinearsum);
    EXPECT_NE(clone->ops->nvlinearsum, x->ops->nvlinearsum);
    N_VDestroy(clone);
  }
}

TEST_F(CvodeKernelsTest, MatrixOperationsGiveSundialsResultsAndTravelWithClones) {
  const sunindextype n = 16;
  SUNMatrix a = matrix(n, false), fa = matrix(n, true), b = matrix(n, false), fb = matrix(n, true);
  fill(a);
  SUNMatCopy(a, fa);
  ASSERT_TRUE(same_bits(SM_DATA_D(a), SM_DATA_D(fa), n * n));
  SUNMatCopy(a, b);
  SUNMatCopy(fa, fb);
  EXPECT_TRUE(same_bits(SM_DATA_D(b), SM_DATA_D(fb), n * n));
  SUNMatScaleAddI(-0.0137, b);
  SUNMatScaleAddI(-0.0137, fb);
  EXPECT_TRUE(same_bits(SM_DATA_D(b), SM_DATA_D(fb), n * n));
  SUNMatrix clone = SUNMatClone(fa);
  ASSERT_NE(clone, nullptr);
  EXPECT_EQ(clone->ops->scaleaddi, fa->ops->scaleaddi);
  EXPECT_NE(clone->ops->scaleaddi, a->ops->scaleaddi);
  SUNMatDestroy(clone);
}

// Factors and solutions equal SUNDIALS' dense solver's, bit for bit, on random matrices
// (pivoting exercised: entries of all signs and sizes) and on a badly scaled one like the
// Newton matrix of a stiff problem.
TEST_F(CvodeKernelsTest, DenseLuGivesSundialsFactorsAndSolutionsBitForBit) {
  for (const sunindextype n : {1, 2, 3, 12, 16}) {
    for (int trial = 0; trial < 20; ++trial) {
      SCOPED_TRACE(testing::Message() << "n " << n << " trial " << trial);
      SUNMatrix a = matrix(n, false), fa = matrix(n, true);
      fill(a);
      if (trial % 2 == 1)  // rows scaled over 12 decades
        for (sunindextype j = 0; j < n; ++j)
          for (sunindextype i = 0; i < n; ++i) SM_ELEMENT_D(a, i, j) *= std::pow(10.0, 12.0 * i / std::max<sunindextype>(n - 1, 1) - 6.0);
      SUNMatCopy(a, fa);
      N_Vector b = vector(n, false), x = vector(n, false), fx = vector(n, true);
      fill(b, -1.0, 1.0);
      SUNLinearSolver reference = SUNLinSol_Dense(b, a, context_);
      SUNLinearSolver fast = make_dense_lu_solver(context_, n);
      ASSERT_NE(fast, nullptr);
      EXPECT_EQ(SUNLinSolGetType(fast), SUNLINEARSOLVER_DIRECT);
      ASSERT_EQ(SUNLinSolInitialize(reference), SUNLS_SUCCESS);
      ASSERT_EQ(SUNLinSolInitialize(fast), SUNLS_SUCCESS);
      ASSERT_EQ(SUNLinSolSetup(reference, a), SUNLS_SUCCESS);
      ASSERT_EQ(SUNLinSolSetup(fast, fa), SUNLS_SUCCESS);
      EXPECT_TRUE(same_bits(SM_DATA_D(a), SM_DATA_D(fa), n * n)) << "LU factors";
      ASSERT_EQ(SUNLinSolSolve(reference, a, x, b, 0.0), SUNLS_SUCCESS);
      ASSERT_EQ(SUNLinSolSolve(fast, fa, fx, b, 0.0), SUNLS_SUCCESS);
      EXPECT_TRUE(same_bits(NV_DATA_S(x), NV_DATA_S(fx), n)) << "solution";
      // In place: x and b the same vector.
      copy(b, fx);
      ASSERT_EQ(SUNLinSolSolve(fast, fa, fx, fx, 0.0), SUNLS_SUCCESS);
      EXPECT_TRUE(same_bits(NV_DATA_S(x), NV_DATA_S(fx), n)) << "solution in place";
      SUNLinSolFree(reference);
      SUNLinSolFree(fast);
    }
  }
}

// A zero pivot is reported as SUNDIALS' dense solver reports it: setup fails
// recoverably (positive), with the column in lastflag.
TEST_F(CvodeKernelsTest, DenseLuReportsASingularMatrixRecoverably) {
  const sunindextype n = 4;
  SUNMatrix a = matrix(n, false), fa = matrix(n, true);
  fill(a);
  for (sunindextype i = 0; i < n; ++i) SM_ELEMENT_D(a, i, 2) = 0.0;  // an exactly zero column
  SUNMatCopy(a, fa);
  N_Vector b = vector(n, false);
  SUNLinearSolver reference = SUNLinSol_Dense(b, a, context_);
  SUNLinearSolver fast = make_dense_lu_solver(context_, n);
  const int expected = SUNLinSolSetup(reference, a);
  EXPECT_GT(expected, 0);
  EXPECT_EQ(SUNLinSolSetup(fast, fa), expected);
  EXPECT_EQ(SUNLinSolLastFlag(fast), SUNLinSolLastFlag(reference));
  SUNLinSolFree(reference);
  SUNLinSolFree(fast);
}

}  // namespace
}  // namespace quadsim::cvode_kernels
