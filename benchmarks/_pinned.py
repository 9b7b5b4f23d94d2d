"""Imported first by every benchmark that times: BLAS and OpenMP pinned to
one thread, before NumPy is imported, here and in every subprocess."""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"
