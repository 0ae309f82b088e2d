"""An exported servo FMU stepped from Python through fmpy, behind the :class:`ijc_rt.servo.ServoBank`
interface that :func:`firmware_sim.rig.run_loop` drives (docs/fmu.md, "couple with a plant").

``FmuServos(path)`` loads one instance of the FMU (fmpy's ``FMU2Slave``); ``inputs`` is the
(joints, 19) array of ``ijc_servo_in_t`` columns, ``step()`` hands the columns the FMU has as
inputs to it, runs one communication step of one control period and reads ``outputs``
(joints, 10) and ``status``.  :func:`fmu_servo_factory` plugs it into
``ijc_rt.scenario.run(s, servo_factory=...)``: the scenario's plant, sensors and references then run
against the FMU instead of the cffi build.
"""
from __future__ import annotations

import re
import weakref
from typing import Any, Callable, Sequence

import numpy as np

from ..core.servo import IN_FIELDS, OUT_FIELDS

_IN_COL = {n: k for k, n in enumerate(IN_FIELDS)}
_OUT_COL = {n: k for k, n in enumerate(OUT_FIELDS)}


def _in_column(member: str) -> int:
    """``bus_pos[2]`` (1-based, as the FMU names it) -> the ``ijc_servo_in_t`` column."""
    m = re.fullmatch(r"(bus_pos|bus_vel)\[(\d+)\]", member)
    return _IN_COL[f"{m.group(1)}{int(m.group(2)) - 1}"] if m else _IN_COL[member]


class FmuServos:
    """The joint servos of one FMU instance, stepped like a :class:`~ijc_rt.servo.ServoBank`.

    Parameters
    ----------
    path : str
        An FMU written by ``ijc-rt export-fmu`` (or the folder it was extracted to).
    instance_name : str
        The FMI instance name (shown in its log messages).
    callbacks : fmpy fmi2CallbackFunctions, optional
        Logger and memory callbacks (default fmpy's: the log goes to stdout).
    logging_on : bool
        ``loggingOn`` of ``fmi2Instantiate`` (every step logs; errors and faults always do).

    Attributes
    ----------
    inputs, outputs : ndarray
        (joints, 19) inputs and (joints, 10) outputs (float64), columns of
        :data:`ijc_rt.servo.IN_FIELDS` / :data:`~ijc_rt.servo.OUT_FIELDS`.
    status : ndarray of uint32
        (joints,) status words of the last step.
    T : float
        The control period [s] (the FMU's default step size).
    """

    out_fields = OUT_FIELDS

    def __init__(self, path: str, instance_name: str = "servo", callbacks: Any = None,
                 logging_on: bool = False) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = md = read_model_description(path)
        self._extracted = not _is_dir(path)
        self._dir = extract(path) if self._extracted else path
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)
        self.T = float(md.defaultExperiment.stepSize)
        vs = md.modelVariables
        joints = sorted({int(v.name.split(".")[0][5:]) for v in vs if v.name.startswith("joint")})
        self.n = len(joints)
        self._in_vr: list[int] = []
        self._in_idx: list[int] = []           # flat index into inputs
        self._out_vr: list[int] = []
        self._out_idx: list[int] = []
        self._st_vr = [0] * self.n
        self._pos0_vr = [0] * self.n
        ncol_in, ncol_out = len(IN_FIELDS), len(OUT_FIELDS)
        for v in vs:
            head, _, member = v.name.partition(".")
            j = int(head[5:]) - 1
            if v.causality == "input":
                self._in_vr.append(v.valueReference)
                self._in_idx.append(j * ncol_in + _in_column(member))
            elif v.causality == "output" and v.type == "Real":
                self._out_vr.append(v.valueReference)
                self._out_idx.append(j * ncol_out + _OUT_COL[member])
            elif member == "status_word":
                self._st_vr[j] = v.valueReference
            elif member == "pos0":
                self._pos0_vr[j] = v.valueReference
        self.inputs = np.zeros((self.n, ncol_in))
        self.outputs = np.zeros((self.n, ncol_out))
        self.status = np.zeros(self.n, dtype=np.uint32)
        self._in_idx_a = np.array(self._in_idx)
        self._out_idx_a = np.array(self._out_idx)
        self.t = 0.0
        self.k = 0
        self._initialized = False

    def __len__(self) -> int:
        return self.n

    def reset(self, pos0: Any = 0.0) -> None:
        """(Re)initialize the instance (``fmi2Reset`` after the first time) with the servos' filters at
        rest at ``pos0`` [rad, motor side] (scalar or one per joint)."""
        if self._initialized:
            self.fmu.reset()
        p = np.broadcast_to(np.asarray(pos0, dtype=float), (self.n,))
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setReal(self._pos0_vr, [float(x) for x in p])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self._initialized = True
        self.t, self.k = 0.0, 0
        self.outputs[...] = 0.0
        self.status[...] = 0

    def step(self, inputs: Any = None, periods: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """One communication step of ``periods`` control periods with the inputs held.

        Parameters
        ----------
        inputs : array_like, optional
            (joints, 19) inputs; None: :attr:`inputs` as filled in place.
        periods : int
            Control periods of this step (the step size is ``periods * T``).

        Returns
        -------
        outputs, status : ndarray
            Views of :attr:`outputs` and :attr:`status` (overwritten by the next step).
        """
        if not self._initialized:
            self.reset()
        if inputs is not None:
            self.inputs[...] = inputs
        flat = self.inputs.reshape(-1)
        self.fmu.setReal(self._in_vr, flat[self._in_idx_a].tolist())
        self.fmu.doStep(self.t, periods * self.T)
        self.k += periods
        self.t = self.k * self.T
        self.outputs.reshape(-1)[self._out_idx_a] = self.fmu.getReal(self._out_vr)
        self.status[:] = np.asarray(self.fmu.getInteger(self._st_vr), dtype=np.int64).astype(np.uint32)
        return self.outputs, self.status

    def close(self) -> None:
        """Terminate and free the instance (and unload the binary)."""
        if getattr(self, "fmu", None) is not None:
            try:
                self.fmu.terminate()
            finally:
                self.fmu.freeInstance()
                self.fmu = None
                if self._extracted:
                    import shutil

                    shutil.rmtree(self._dir, ignore_errors=True)


#: live FmuLog objects by the id they pass as componentEnvironment (see :func:`_logger`)
_LOGS: "weakref.WeakValueDictionary[int, FmuLog]" = weakref.WeakValueDictionary()
_LOGGER: list[Any] = []          # the one logger thunk of the process, kept alive for good


def _logger() -> Any:
    """The process's one Python logger for :class:`FmuLog`.

    fmpy's native proxy (``addLoggerProxy``), which formats the FMU's printf-style arguments, keeps
    ONE target logger for the whole process: every registration replaces it, also for fmpy's own
    default callbacks.  So one thunk is registered once and never freed; it hands a message to the
    FmuLog whose id is the componentEnvironment, and prints the others as fmpy does.
    """
    if not _LOGGER:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE

        def log(env: Any, name: Any, status: int, category: Any, message: Any) -> None:
            text = message.decode("utf-8", "replace") if message else ""
            target = _LOGS.get(int(env or 0))
            if target is None:
                label = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"][status] if 0 <= status < 6 else status
                print(f"[{label}] {text}")
            else:
                target.messages.append((int(status), category.decode() if category else "", text))
                if target.echo:
                    print(f"[{status}] {text}")

        _LOGGER.append(fmi2CallbackLoggerTYPE(log))
    return _LOGGER[0]


class FmuLog:
    """FMI 2 callbacks that keep the FMU's log messages and count its memory requests.

    Pass :attr:`callbacks` to :class:`FmuServos` (or fmpy's ``instantiate``).  Messages are
    formatted by fmpy's native logger proxy (the FMU's printf-style arguments).  Keep the FmuLog
    alive as long as an instance that uses its callbacks.

    Attributes
    ----------
    messages : list of (int, str, str)
        (fmi2Status, category, message) of every log call.
    allocs : list of int
        Bytes of every ``allocateMemory`` call.
    frees : int
        Number of ``freeMemory`` calls with a non-NULL pointer.
    """

    _next_id = 1

    def __init__(self, echo: bool = False) -> None:
        from ctypes import byref, c_void_p

        from fmpy import calloc, free
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions
        from fmpy.logging import addLoggerProxy

        self.messages: list[tuple[int, str, str]] = []
        self.allocs: list[int] = []
        self.frees = 0
        self.echo = echo
        self.id = FmuLog._next_id
        FmuLog._next_id += 1
        _LOGS[self.id] = self

        def alloc(n: int, size: int) -> Any:
            self.allocs.append(int(n) * int(size))
            return calloc(n, size)

        def release(ptr: Any) -> None:
            if ptr:
                self.frees += 1
            free(ptr)

        cb = fmi2CallbackFunctions()
        self._keep = (fmi2CallbackAllocateMemoryTYPE(alloc), fmi2CallbackFreeMemoryTYPE(release))
        cb.logger = _logger()
        cb.allocateMemory, cb.freeMemory = self._keep
        cb.componentEnvironment = c_void_p(self.id)
        addLoggerProxy(byref(cb))
        self.callbacks = cb

    def text(self) -> str:
        """Every message, one per line."""
        return "\n".join(m for _, _, m in self.messages)


def _is_dir(path: str) -> bool:
    import os

    return os.path.isdir(path)


def fmu_servo_factory(path: str, **kw: Any) -> Callable[[Sequence[Any]], FmuServos]:
    """``servo_factory`` for :func:`ijc_rt.scenario.run`: the scenario's servos are those of the FMU
    ``path`` (exported from the same scenario; batch 1).

    Raises
    ------
    ValueError
        When the scenario has another number of joints than the FMU.
    """

    def make(configs: Sequence[Any]) -> FmuServos:
        bank = FmuServos(path, **kw)
        if len(configs) != bank.n:
            bank.close()
            raise ValueError(f"{path}: the FMU has {bank.n} joint servos, the run needs {len(configs)} "
                             "(export the same scenario; batch 1)")
        return bank

    return make
