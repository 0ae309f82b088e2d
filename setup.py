"""Build glue: setuptools has no pyproject key for cffi modules."""
from setuptools import setup

setup(cffi_modules=["ijc_rt/_build.py:ffi_double", "ijc_rt/_build.py:ffi_float"])
