"""``HostFloat``: the host single-precision build of csrc/, stepped exactly like the target."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..core._lib import backend
from ..core.config import ServoConfig
from ..core.errors import raise_for_code


class HostFloat:
    """The host float build of the same sources, stepped like the target (the PIL reference).

    Buffers are sized by the build's own IJC_SERVO_IN_N / IJC_SERVO_OUT_N; every
    servo has ``ijc_adapt_t`` storage attached (used by adaptive servos only).

    Parameters
    ----------
    configs : sequence of ServoConfig
        One config per servo.

    Attributes
    ----------
    inputs : ndarray
        (n, IJC_SERVO_IN_N) float32 input buffer.
    outputs : ndarray
        (n, IJC_SERVO_OUT_N) float32 output buffer.
    status : ndarray
        (n,) uint32 status words.

    Raises
    ------
    ijc_rt.core.errors.IjcConfigError
        A config rejected by ``ijc_servo_init``.
    """

    def __init__(self, configs: Sequence[ServoConfig]) -> None:
        be = self._be = backend("float")
        self.n = len(configs)
        self._s = be.ffi.new("ijc_servo_t[]", self.n)
        self._ad = be.ffi.new("ijc_adapt_t[]", self.n)     # storage for adaptive servos
        for i, c in enumerate(configs):
            be.lib.ijc_servo_attach_adaptive(self._s + i, self._ad + i)
            raise_for_code(int(be.lib.ijc_servo_init(self._s + i, c.to_c(be))), c.values(), f"servo {i}")
        self.inputs = np.zeros((self.n, int(be.lib.IJC_SERVO_IN_N)), np.float32)
        self.outputs = np.zeros((self.n, int(be.lib.IJC_SERVO_OUT_N)), np.float32)
        self.status = np.zeros(self.n, np.uint32)
        self._c = [be.ffi.cast(t, be.ffi.from_buffer(a)) for t, a in
                   (("ijc_servo_in_t *", self.inputs), ("ijc_servo_out_t *", self.outputs),
                    ("uint32_t *", self.status))]

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset every servo; filters start at rest at ``pos0``.

        Parameters
        ----------
        pos0 : float or array_like, optional
            Initial position [rad], scalar or (n,).
        """
        p = np.ascontiguousarray(np.broadcast_to(np.asarray(pos0, np.float32), (self.n,)))
        self._be.lib.ijc_servo_reset_batch(self._s, self.n, self._be.ffi.cast("real_t *", self._be.ffi.from_buffer(p)))

    def step(self, inputs: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """One control period of every servo (one C call).

        Parameters
        ----------
        inputs : array_like or None, optional
            (n, IJC_SERVO_IN_N) inputs copied into :attr:`inputs`; None: use the buffer as is.

        Returns
        -------
        outputs : ndarray
            :attr:`outputs` (overwritten by the next call).
        status : ndarray
            :attr:`status`.
        """
        if inputs is not None:
            self.inputs[...] = inputs
        self._be.lib.ijc_servo_step_batch(self._s, self.n, *self._c)
        return self.outputs, self.status
