"""The binding of the C blocks: the two cffi builds of ``csrc/`` (double and float) and the
Python face of each block (configs, ``PI``/``Saturation``/``StateVariableFilter``, ``ServoBank``,
the RLS estimator, the adaptive loop and the VSA command block), the C constants as Python enums
and the error table."""
