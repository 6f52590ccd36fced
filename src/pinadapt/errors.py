"""The exceptions and warnings pinadapt raises on purpose.

Every error is a :class:`PinadaptError`; catch that to handle all of them. Each subclass
stores what was wrong (file, field, value, time) as attributes and says it in its message.
Every warning is a :class:`PinadaptWarning`: something unusual that pinadapt accepted,
saying what it assumed.
"""

from __future__ import annotations

import builtins
import difflib
import math


class PinadaptError(Exception):
    """Root of every error pinadapt raises on purpose."""


class URDFError(PinadaptError, ValueError):
    """A robot description that cannot be used: missing file, bad XML, bad content.

    Attributes:
        path: the file (or ``"<string>"`` for XML given as text).
        element: the URDF element at fault (``"link 'link2'"``), or None.

    """

    def __init__(self, path: str, problem: str, element: str | None = None):
        self.path = str(path)
        self.element = element
        self.problem = problem
        where = f"{self.path}: {element}: " if element else f"{self.path}: "
        super().__init__(where + problem)


class UnknownRobotError(PinadaptError, KeyError):
    """A robot name that is neither a file, ``"two_link"``, nor a fixed-base robot name.

    Attributes:
        name: the name asked for.
        choices: the names that are accepted.

    """

    def __init__(self, name: str, choices: list[str], reason: str | None = None):
        self.name = name
        self.choices = list(choices)
        reason = reason or "is not a file, 'two_link', nor a fixed-base example-robot-data robot"
        close = difflib.get_close_matches(str(name), self.choices, n=3, cutoff=0.6)
        hint = f" Did you mean {' or '.join(close)}?" if close and name not in close else ""
        super().__init__(f"{name!r} {reason}.{hint} Valid names: {', '.join(self.choices)}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


class InputError(PinadaptError, ValueError):
    """An argument of the wrong shape, a non-finite value, or a gain that is not allowed."""


class SimulationError(PinadaptError, RuntimeError):
    """A closed-loop run or a control step that cannot go on.

    Attributes:
        time: simulated time [s] at which it stopped, or None when unknown.

    """

    def __init__(self, message: str, time: float | None = None):
        self.time = time
        self.reason = message
        super().__init__(message if time is None else f"t = {time:.6g} s: {message}")


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP (a batch scheduler, ``docker stop``, ``timeout``, a closed
    terminal), raised where the signal lands so that it stops everything Ctrl-C stops, the
    same way.

    Attributes:
        signum: the signal's number; name: its name (``"SIGTERM"``).

    """

    def __init__(self, signum: int):
        import signal

        self.signum = int(signum)
        self.name = signal.Signals(signum).name
        super().__init__(f"terminated ({self.name})")


#: The signal that is stopping the process (set by the ``pinadapt`` command's handlers
#: of SIGTERM and SIGHUP before they raise :class:`Terminated`); Ctrl-C when not set.
_STOP = {"signum": 2}


def record_stop(signum: int) -> None:
    """Note that the process is stopping on ``signum`` (what :func:`stop_words` says)."""
    _STOP["signum"] = int(signum)


def stopping_signal() -> int:
    """The signal the process is stopping on (2, SIGINT, for Ctrl-C)."""
    return _STOP["signum"]


def stop_words() -> str:
    """``"interrupted (Ctrl-C)"``, or ``"terminated (SIGTERM)"`` (or SIGHUP) when that is
    the signal the process is stopping on.
    """
    signum = _STOP["signum"]
    if signum == 2:
        return "interrupted (Ctrl-C)"
    import signal

    return f"terminated ({signal.Signals(signum).name})"


class Interrupted(SimulationError):
    """Ctrl-C, SIGTERM or SIGHUP stopped the run (or the command); what was finished is kept.

    Attributes:
        partial: what was finished when it stopped (rows of a sweep, results of a run), or
            None.
        signum: the signal that stopped it (SIGINT for Ctrl-C).

    """

    def __init__(self, message: str | None = None, time: float | None = None, partial=None):
        self.partial = partial
        self.signum = stopping_signal()
        super().__init__(stop_words() if message is None else message, time)


class EstimatorOverflowError(SimulationError):
    """The exponential law's running integral left the range where exp(-s) is finite.

    Attributes:
        parameter: name (or index) of the first parameter whose integral overflowed.
        integral: the value of its running integral s.
        limit: the integral at which this parameter's estimate leaves double precision (it
            depends on its scale c and gain g), or None when not known.
        dt: the period [s] whose step u dt took the integral there, or None.

    """

    def __init__(
        self,
        parameter: str | int,
        integral: float,
        time: float | None = None,
        limit: float | None = None,
        dt: float | None = None,
    ):
        self.parameter = parameter
        self.integral = float(integral)
        self.limit = None if limit is None else float(limit)
        self.dt = None if dt is None else float(dt)
        where = (
            "(exp(-s) overflows for s < -709)"
            if self.limit is None
            else f"(with this parameter's scale and gain, for s < {self.limit:.6g})"
        )
        if self.dt is not None and not math.isfinite(self.integral):
            where += f": the step u dt itself overflowed, with dt = {self.dt:g} s"
        super().__init__(
            f"exponential law overflow for parameter {parameter!r}: at running integral "
            f"s = {integral:.6g} the estimate exceeds double precision {where}",
            time,
        )

    def at(self, time: float, parameter: str) -> EstimatorOverflowError:
        """The same error, told with the simulated time and the parameter's name."""
        return EstimatorOverflowError(parameter, self.integral, time, self.limit, self.dt)


class MeasurementError(PinadaptError, RuntimeError):
    """A control period whose measurement the controller's guard refused (a period that is
    not positive or far from the nominal one, a non-finite state, a jump).

    Attributes:
        reason: what was wrong, in words.
        time: controller time [s] of the period.

    """

    def __init__(self, reason: str, time: float):
        self.reason = reason
        self.time = time
        super().__init__(f"t = {time:.6g} s: measurement refused: {reason}")


class OutputError(PinadaptError, OSError):
    """A file pinadapt writes cannot be written: a full disk, a read-only or vanished
    folder, no permission. What was written before stays readable.

    Attributes:
        path: the file; cause: the system's reason (``"No space left on device"``).

    """

    def __init__(self, path, cause: str):
        self.path = str(path)
        self.cause = cause
        super().__init__(f"{self.path}: cannot be written: {cause}")


class EngineMismatchError(PinadaptError, RuntimeError):
    """Another physics engine's model of the robot disagrees with Pinocchio's; the message
    names the joint or body and the quantity (mass matrix, bias forces).
    """


class MissingExtraError(PinadaptError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""

    def __init__(self, module: str, extra: str, alternative: str = ""):
        self.module = module
        self.extra = extra
        super().__init__(
            f"{module} is needed for this and is not installed: pip install 'pinadapt[{extra}]'"
            + (f" ({alternative})" if alternative else "")
        )


class CompiledUnavailableError(PinadaptError, RuntimeError):
    """The compiled control period was asked for and cannot be used here.

    Attributes:
        reason: why (not installed, built against another pin, an unsupported law, ...).

    """

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(f"the compiled control period cannot be used: {reason}")


class PinadaptWarning(UserWarning):
    """Root of every warning pinadapt gives: input it accepted, and what it assumed."""


class URDFWarning(PinadaptWarning):
    """A robot description pinadapt loads although it is unusual; the message says what it
    assumed (a massless link with inertia, an undeclared namespace prefix, ...).
    """


class PhysicalConsistencyWarning(URDFWarning):
    """An inertia that Pinocchio can use but that no rigid body can have."""


class CompiledUnavailableWarning(PinadaptWarning):
    """The compiled control period is not installed or does not load: the Python one runs."""


class MarginWarning(PinadaptWarning):
    """A sampled-loop margin of the chosen gains is exceeded along the planned motion."""


class MeasurementWarning(PinadaptWarning):
    """A control period whose measurement the guard refused, answered as its policy says."""


class SimulationWarning(PinadaptWarning):
    """A run goes ahead on an assumption it states (e.g. a joint that moves no mass is held)."""


def warning_class(name: str) -> type[Warning]:
    """The warning class of that name: one of pinadapt's, a built-in one, else UserWarning
    (to say again a warning that crossed a process boundary by name).
    """
    found = globals().get(name, getattr(builtins, name, None))
    return found if isinstance(found, type) and issubclass(found, Warning) else UserWarning
