"""Build glue: setuptools has no pyproject key for cffi modules; the wheel also ships the C
sources and mk/cross.mk (as ``ijc_rt/pil/_src``) so that an installed copy can cross-compile the
PIL firmware (``ijc_rt.pil.toolchain``)."""
import glob
import os
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyWithFirmwareSources(build_py):
    """build_py + csrc/*.[ch] and mk/cross.mk copied to ``ijc_rt/pil/_src`` in the build tree."""

    def run(self) -> None:
        super().run()
        dst = os.path.join(self.build_lib, "ijc_rt", "pil", "_src")
        for pattern, sub in (("csrc/*.c", "csrc"), ("csrc/*.h", "csrc"), ("mk/cross.mk", "mk")):
            os.makedirs(os.path.join(dst, sub), exist_ok=True)
            for f in glob.glob(pattern):
                shutil.copy2(f, os.path.join(dst, sub))


setup(cffi_modules=["ijc_rt/core/_build.py:ffi_double", "ijc_rt/core/_build.py:ffi_float",
                     "firmware_sim/_build_kernel.py:ffi"],
      cmdclass={"build_py": BuildPyWithFirmwareSources})
