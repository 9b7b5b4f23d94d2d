"""The one compiled part: the arrowhead KKT solver that IPOPT loads at run time
(``dampopt.optimise.kkt``). It is a plain C shared library with no Python API,
``libdampopt_arrow.so`` (``.dylib``, ``.dll``) inside the installed package,
built by ``build_ext`` (so by ``pip install .`` and ``pip install -e .``) with
the C compiler pip uses for any package with C code. Without a working one the
install still succeeds, with one warning, and IPOPT uses MUMPS.

In a checkout: ``python setup.py build_ext --inplace`` puts it in src/dampopt/optimise/."""

import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

try:
    from setuptools.errors import CCompilerError, PlatformError
except ImportError:  # setuptools < 59
    from distutils.errors import CCompilerError, DistutilsPlatformError as PlatformError

#: dampopt.optimise.kkt.LIBRARY, which finds it next to kkt.py
NAME = "dampopt.optimise.libdampopt_arrow"
SUFFIX = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")


class SharedLibrary(Extension):
    """A C library that a program loads by path (IPOPT's ``hsllib``), not a
    Python module: no ``PyInit``, no Python import library, no ABI tag."""


class BuildExt(build_ext):
    def get_ext_filename(self, fullname):
        # called with the dotted name and with its last part alone (build_ext.get_ext_fullpath)
        if fullname in (NAME, NAME.rsplit(".", 1)[1]):
            return fullname.replace(".", "/") + SUFFIX
        return super().get_ext_filename(fullname)

    def build_extension(self, ext):
        if not isinstance(ext, SharedLibrary):
            return super().build_extension(ext)
        msvc = self.compiler.compiler_type == "msvc"
        try:
            objects = self.compiler.compile(ext.sources, output_dir=self.build_temp,
                                            extra_postargs=["/O2"] if msvc else ["-O2"])
            # its symbols are exported by MA27_EXPORT in the C file (dllexport on Windows)
            self.compiler.link_shared_object(objects, self.get_ext_fullpath(ext.name), build_temp=self.build_temp,
                                             libraries=[] if msvc else ["m"])
        except (CCompilerError, PlatformError, OSError) as err:
            print(f"WARNING: dampopt: the arrowhead KKT solver ({ext.sources[0]}) was not built, no working "
                  f"C compiler ({str(err).splitlines()[0] if str(err) else type(err).__name__}); "
                  "dampopt installs without it and IPOPT uses MUMPS, 1.2-3.8x slower", file=sys.stderr)


# optional: a library that was not built is not copied into the package (build_ext --inplace, pip install -e)
setup(ext_modules=[SharedLibrary(NAME, ["src/dampopt/optimise/arrow_ldl.c"], optional=True)],
      cmdclass={"build_ext": BuildExt})
