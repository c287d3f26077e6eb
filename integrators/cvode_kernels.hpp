#pragma once
// The vector, matrix and dense linear-solver operations CVODE spends its time in, compiled
// with the project's optimisation and put behind SUNDIALS' own interfaces
// (docs/performance.md §6). Debian's SUNDIALS 6.4 libraries are built without
// optimisation: a 16-element N_VLinearSum took 360 instructions and a 16 x 16 dense
// back-substitution 7300, most of a cvode_bdf run.
//
// Internal to the integrators library.

#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

namespace quadsim::cvode_kernels {

// Replaces the element-wise operations of a serial N_Vector that CVODE uses on every step
// (linear sums, scaling, weighted norms, the error-weight operations) by loops with the
// same arithmetic, element by element. CVODE clones every vector it allocates from the
// one given to CVodeInit, and a clone copies the operations, so this is called once, on
// that vector, before CVodeInit.
void use_fast_vector_operations(N_Vector serial_vector);

// The same for a dense SUNMatrix: copy, A = c A + I (the Newton matrix I - gamma J), and
// clone, so that the copies CVODE keeps (the saved Jacobian) have them too.
void use_fast_matrix_operations(SUNMatrix dense_matrix);

// A direct linear solver for dense square SUNMatrix systems with the factorisation and
// substitutions of SUNDIALS' dense solver, the same arithmetic in the same order (the same
// results, bit for bit): LU with partial pivoting, in place, in setup; forward and back
// substitution in solve. Setup reports SUNLS_LUFACT_FAIL (recoverable: CVODE retries with
// a smaller step) for a zero pivot. nullptr if out of memory.
SUNLinearSolver make_dense_lu_solver(SUNContext context, sunindextype n);

}  // namespace quadsim::cvode_kernels
