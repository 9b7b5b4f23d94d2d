"""Optimising a study: the study as CasADi functions and the epigraph min–max
NLP, the linear solver IPOPT factorizes its KKT systems with (the compiled
arrowhead solver, ``libdampopt_arrow``, lives beside ``kkt.py``), seeded
multistart, the exchange on the continuous frequency, the basins of the
search, the reviewer's re-verification of a design, and the runner that ends
an optimisation or an evaluation in an ``Outcome``."""
