"""numba settings shared by the DEM kernels.

The OpenMP threading layer scaled best on 2 cores in the throughput probe (dem-notes.md);
``error_model="numpy"`` drops division checks (4x on the force loop).
"""

import numba

if numba.config.THREADING_LAYER == "default":
    numba.config.THREADING_LAYER = "omp"

JIT = dict(cache=True, error_model="numpy", fastmath=True, nogil=True)
