"""The version of the numbers a sweep case produces.

``RESULTS_VERSION`` enters every sweep case's key (see :mod:`dampopt.campaign.cases`),
so a store never hands back a result computed by different numerics. Bump it
whenever the numbers a case produces may change: the model equations, the
NLP or its solver settings, the verification grid, the result fields, a
default of the config schema that ``canonical_study`` does not already
spell out. It is deliberately not the package version, which is static.

``tests/test_results_version.py`` guards it: a small evaluated study's
fingerprint is recorded in ``tests/data/results_fingerprint.json`` with the
version it was recorded under, and the test fails when the numbers change
while this version does not. After bumping, re-record with
``PYTHONPATH=src python3 tests/test_results_version.py --record``.
"""

RESULTS_VERSION = "2026.12.5"
