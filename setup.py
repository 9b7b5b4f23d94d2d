"""The one compiled part: the KKT solver IPOPT loads at run time (``dampopt.kkt``).
It is a plain C library (no Python API), built as an extension module so that
pip compiles it with the package."""

from setuptools import Extension, setup

setup(ext_modules=[Extension("dampopt._arrow_ldl", ["src/dampopt/arrow_ldl.c"],
                             extra_compile_args=["-O2"], optional=True)])
