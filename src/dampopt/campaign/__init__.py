"""Campaigns of many studies: batch sweeps (a base study and axes of overrides,
run case by case into a resumable store keyed by each case's content, on a
local pool or a Dask cluster), related studies and the monotonicity they
promise, and the version of the numbers a sweep case produces."""
