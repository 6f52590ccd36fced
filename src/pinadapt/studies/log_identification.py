"""Identify a robot from the log it wrote: ``pinadapt identify --log``.

The log's joints are matched to the robot's by name and the robot's other joints are held
(:mod:`.log_matching`). The samples become smooth signals (:mod:`.log_signals`); the last
``validate`` fraction of the log's time is kept out of the fit. The model is

    tau = Y(q, dq, ddq) pi + Fv dq + Fc tanh(dq / w) + offset [+ armature ddq]

with Y Pinocchio's joint-torque regressor on the filtered signals. Each joint's rows are
weighted by the inverse standard deviation of its residual (Gautier & Khalil), from a first
linear fit which also picks each joint's sign width w. The fit is the physically
consistent least squares of :mod:`.physical_fit` (a Gaussian prior toward the URDF keeps
what the data does not see). A URDF holds only viscous and Coulomb friction with an exact
sign, so the model written to ``identified.urdf`` is fitted again with that friction (its
best fit as a URDF). Plain weighted least squares on the columns the data identifies is
reported beside both, and every model, the URDF as it is included, is judged by its RMS
torque error on the held-out samples, at the times the robot logged them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..laws.pseudo_inertia import smallest_eigenvalue
from ..logs import RobotLog
from ..model.regressor import MASS_FLOOR, RADIUS_FLOOR
from ..model.robot import Robot
from ..validation import positive_scalar
from .log_matching import Matched, match
from .log_model import (
    FRICTION_MODELS,
    Columns,
    Model,
    Samples,
    fit_samples,
    friction_columns,
    identified_links,
    logged_samples,
    nominal_model,
    rms,
)
from .log_signals import Filtering, clean, median_rate, segments
from .physical_fit import LinkInertia, Problem, Solution, compress, physical, physical_std, solve
from .settings import setting

#: Widths [rad/s or m/s] of the smooth sign tanh(dq / w) tried per joint (0: exact sign).
SIGN_WIDTHS = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
#: The fit uses the filtered signals at this many times the cut-off frequency.
FIT_RATE_PER_CUTOFF = 10.0
#: Samples of the fit per unknown, at least (times the joints per sample).
ROWS_PER_UNKNOWN = 2
#: A column whose scaled pivot in the data is below this is not identified by the data.
IDENTIFIED_PIVOT = 1e-6
#: A joint whose filtered RMS speed in the fit is below this [rad/s or m/s] does not move:
#: its velocity is noise, so its armature, viscous and Coulomb terms stay at the prior.
STILL_SPEED = 1e-2
#: Where velocities are chosen (``auto``), the logged ones are used when they differ from the
#: derivative of the filtered positions by at most this (RMS, relative to the speed).
VELOCITY_AGREEMENT = 0.01
VELOCITIES = ("auto", "logged", "differentiated")


@dataclass(frozen=True)
class LogIdentificationSettings:
    """Settings of an identification from a log (``pinadapt identify --log``)."""

    validate: float = setting(
        0.3, "fraction of the log's time, at its end, kept out of the fit to validate it"
    )
    friction: str = setting(
        "viscous-coulomb-offset", "friction model per joint", choices=tuple(FRICTION_MODELS)
    )
    sign_width: float | None = setting(
        None,
        "width w of Coulomb friction's smooth sign tanh(dq / w), 0 for the exact sign",
        "rad/s or m/s",
        default_text=f"chosen per joint among {', '.join(map(str, SIGN_WIDTHS))}",
    )
    cutoff: float = setting(10.0, "cut-off frequency of the zero-phase low-pass", "Hz")
    rate: float | None = setting(
        None, "resampling rate", "Hz", default_text="the log's median rate"
    )
    velocities: str = setting(
        "auto",
        "velocities: the logged ones (filtered), the derivative of the filtered positions "
        "(always when the log has none), or auto: the logged ones unless they differ from that "
        "derivative by more than 1 % RMS (a lag or a filter in the robot's estimate)",
        choices=VELOCITIES,
    )
    prior: float = setting(
        1.0,
        "prior standard deviation of each link's inertial parameters toward the URDF, in "
        "units of the link's own mass, m r and m r^2",
    )

    def __post_init__(self):
        if not (isinstance(self.validate, int | float) and 0 <= self.validate < 1):
            raise InputError(f"validate must be in [0, 1), got {self.validate!r}")
        positive_scalar(self.cutoff, "cutoff")
        positive_scalar(self.prior, "prior")
        if self.rate is not None:
            positive_scalar(self.rate, "rate")
        if self.sign_width is not None and not (
            math.isfinite(self.sign_width) and self.sign_width >= 0
        ):
            raise InputError(f"sign_width must be >= 0, got {self.sign_width!r}")
        if self.friction not in FRICTION_MODELS:
            raise InputError(
                f"friction must be one of {list(FRICTION_MODELS)}, got {self.friction!r}"
            )
        if self.velocities not in VELOCITIES:
            raise InputError(f"velocities must be one of {VELOCITIES}, got {self.velocities!r}")


@dataclass
class Fit:
    """One consistent fit: its model, the solver's solution, and standard deviations of each
    link's :func:`~pinadapt.studies.physical_fit.physical` values (len(links), 10) and of x.
    """

    model: Model
    solution: Solution
    link_std: np.ndarray
    x_std: np.ndarray

    def link_values(self, links: list[LinkInertia]) -> dict[str, dict]:
        """Each link's mass [kg], centre of mass (3,) [m] and inertia about it (Ixx, Ixy,
        Iyy, Ixz, Iyz, Izz) [kg m^2] in the link's frame, with standard deviations, and the
        URDF's.
        """
        values = {}
        for i, link in enumerate(links):
            own, std, urdf = (
                physical(self.solution.link(i)),
                self.link_std[i],
                physical(link.nominal),
            )
            values[link.name] = {
                "mass": float(own[0]),
                "mass_std": float(std[0]),
                "com": own[1:4].tolist(),
                "com_std": std[1:4].tolist(),
                "inertia": own[4:].tolist(),
                "inertia_std": std[4:].tolist(),
                "urdf": {
                    "mass": float(urdf[0]),
                    "com": urdf[1:4].tolist(),
                    "inertia": urdf[4:].tolist(),
                },
            }
        return values

    def friction(self, joints: list[str]) -> dict[str, dict]:
        """Per joint: each term's value and standard deviation, and the sign width."""
        table: dict[str, dict] = {j: {} for j in joints}
        columns = self.model.columns
        for (term, j), value, std in zip(columns.kinds, self.model.x, self.x_std, strict=True):
            table[joints[j]][term] = float(value)
            table[joints[j]][f"{term}_std"] = float(std)
        if any(term == "coulomb" for term, _ in columns.kinds):
            for j, name in enumerate(joints):
                table[name]["sign_width"] = float(columns.widths[j])
        return table

    def consistent(self, links: list[LinkInertia]) -> bool:
        """Every link's pseudo-inertia is positive definite and every armature, viscous and
        Coulomb coefficient >= 0 (true by construction; checked).
        """
        bodies = all(smallest_eigenvalue(self.solution.link(i)) > 0 for i in range(len(links)))
        kinds = self.model.columns.kinds
        signs = all(v >= 0 for (t, _), v in zip(kinds, self.model.x, strict=True) if t != "offset")
        return bool(bodies and signs)


@dataclass
class LogIdentification:
    """What an identification from a log found. ``summary()`` is identification.json.

    Attributes:
        matched: the log matched to the robot (:class:`~.log_matching.Matched`).
        links: the identified links; massless: links whose mass went to another.
        identified: the consistent fit with the chosen friction model.
        exported: the consistent fit with a URDF's friction, written to identified.urdf.
        least_squares: plain weighted least squares (the data's independent columns).
        nominal: the URDF as it is.
        fit, validation: the samples fitted (filtered) and held out (as logged).

    """

    matched: Matched
    settings: LogIdentificationSettings
    links: list[LinkInertia]
    massless: list[str]
    identified: Fit
    exported: Fit
    least_squares: Model
    nominal: Model
    fit: Samples
    validation: Samples
    preprocessing: dict
    data: dict

    @property
    def robot(self) -> Robot:
        """The robot identified (the log's joints; the others held)."""
        return self.matched.robot

    def predict(self, model: str, samples: Samples) -> np.ndarray:
        """Torque (n, k) of ``model``: ``"identified"``, ``"exported"``, ``"least_squares"``
        or ``"nominal"``.
        """
        found = getattr(self, model)
        return (found.model if isinstance(found, Fit) else found).torque(samples)

    def held_out_rms(self, model: str) -> list[float] | None:
        """Per-joint RMS torque error [N m or N] of ``model`` on the held-out samples."""
        return rms(self.validation.tau - self.predict(model, self.validation))

    def base_parameters(self, standard: np.ndarray) -> np.ndarray:
        """The robot's base parameters (r,) of standard inertial parameters (10 nb,) (with
        the robot's armature at the URDF's, when it has any).
        """
        base = self.robot.base_parameters()
        armature = np.asarray(self.robot.model.armature)[: base.n_standard - standard.size]
        return base.base(np.concatenate((standard, armature)))

    def summary(self) -> dict:
        """The JSON-ready document of the identification."""
        robot = self.robot
        joints = robot.joint_names
        base = robot.base_parameters()
        return {
            "robot": robot.name,
            "log": self.matched.log.source,
            "joints": joints,
            "held_joints": {
                n: (None if math.isnan(v) else v) for n, v in self.matched.held.items()
            },
            "ignored_columns": self.matched.ignored,
            "settings": vars(self.settings),
            "preprocessing": self.preprocessing,
            "physically_consistent": self.identified.consistent(self.links),
            "base_parameter_count": self.data["base_parameter_count"],
            "condition_number": self.data["condition_number"],
            "unidentified": self.data["unidentified"],
            "validation": {
                "rms_torque": self.held_out_rms("identified"),
                "samples": len(self.validation),
                "from_time": float(self.validation.t[0]) if len(self.validation) else None,
            },
            "nominal": {"rms_torque": self.held_out_rms("nominal")},
            "least_squares": {
                "rms_torque": self.held_out_rms("least_squares"),
                "physically_consistent": self.data["least_squares_consistent"],
                "inconsistent_bodies": self.data["least_squares_inconsistent"],
            },
            "urdf_model": {
                "friction": "viscous + Coulomb with an exact sign, as a URDF holds them",
                "rms_torque": self.held_out_rms("exported"),
                "physically_consistent": self.exported.consistent(self.links),
                "links": self.exported.link_values(self.links),
                "friction_per_joint": self.exported.friction(joints),
            },
            "fit": {
                "rms_torque_filtered": rms(self.fit.tau - self.predict("identified", self.fit)),
                "samples": len(self.fit),
                "newton_steps": self.identified.solution.newton,
                "duality_gap": gap if math.isfinite(gap := self.identified.solution.gap) else None,
                "converged": self.identified.solution.converged
                and self.exported.solution.converged,
            },
            "links": self.identified.link_values(self.links),
            "links_massless": self.massless,
            "friction": self.identified.friction(joints),
            "base_parameters": {
                "names": base.names(),
                "identified": self.base_parameters(self.identified.model.standard).tolist(),
                "least_squares": self.base_parameters(self.least_squares.standard).tolist(),
                "urdf": self.base_parameters(self.nominal.standard).tolist(),
            },
        }


@dataclass
class Prepared:
    """The log's samples for the fit (filtered, every ``step``-th at the resampling
    ``rate`` [Hz]) and held out (as logged), and what was done to get them.
    """

    fit: Samples
    validation: Samples
    rate: float
    step: int
    report: dict


def prepare(matched: Matched, settings: LogIdentificationSettings) -> Prepared:
    """Clean, split at the validation time, segment, smooth and sample the log.

    Raises:
        InputError: a cut-off too close to the sampling rate, or a held-out part with no
            segment long enough for the filter.

    """
    robot, source = matched.robot, matched.log.source
    cleaned, cleaning = clean(matched.log)
    rate = settings.rate or median_rate(cleaned.t)
    if settings.cutoff >= 0.45 * rate:
        raise InputError(
            f"cutoff {settings.cutoff:g} Hz must be below 0.45 x the sampling rate {rate:g} Hz"
        )
    filtering = Filtering(
        settings.cutoff, rate=rate, differentiate=settings.velocities == "differentiated"
    )
    split_at = cleaned.t[0] + (1 - settings.validate) * (cleaned.t[-1] - cleaned.t[0])
    fit_log = cleaned.rows(cleaned.t < split_at) if settings.validate > 0 else cleaned
    fit_parts, fit_dropped = segments(fit_log, filtering, rate, minimum=0.0)
    disagreement = velocity_disagreement(fit_parts)
    differentiate = cleaned.dq is None or settings.velocities == "differentiated"
    if settings.velocities == "auto" and disagreement is not None:
        differentiate = float(np.max(disagreement)) > VELOCITY_AGREEMENT
    if differentiate:
        fit_parts = [part.differentiated() for part in fit_parts]
    filtering = Filtering(settings.cutoff, rate=rate, differentiate=differentiate)
    step = max(1, int(round(rate / (FIT_RATE_PER_CUTOFF * settings.cutoff))))
    fit = fit_samples(robot, fit_parts, step)
    check_parts: list = []
    check_dropped: list = []
    if settings.validate > 0:
        held_out = cleaned.rows(cleaned.t >= split_at)
        check_parts, check_dropped = segments(held_out, filtering, rate, minimum=0.0)
        if not check_parts:
            span = held_out.t[-1] - held_out.t[0] if held_out.samples else 0.0
            raise InputError(
                f"{source}: the held-out part (last {settings.validate:.0%}, {span:.3g} s, "
                f"{held_out.samples} samples) is shorter than the filter's two ends "
                f"({2 / settings.cutoff:.3g} s at {settings.cutoff:g} Hz): the log is too "
                "short for its validation part; lower --validate or record a longer log"
            )
        validation = logged_samples(robot, held_out, check_parts)
    else:
        validation = logged_samples(robot, cleaned, [])
    report = {
        "samples": matched.log.samples,
        "repeated_stamps_merged": cleaning.repeated_stamps,
        "repeated_samples_dropped": cleaning.repeated_samples,
        "rate": rate,
        "resampling": (
            "onto an even grid at the rate: positions and velocities by a cubic spline, "
            "torques linearly"
        ),
        "filter": (
            f"Butterworth low-pass of order {filtering.order} at {settings.cutoff:g} Hz, "
            "forwards and backwards (zero phase)"
        ),
        "velocities": (
            "derivative of the filtered positions" if differentiate else "logged, filtered"
        ),
        "velocity_disagreement": None if disagreement is None else disagreement.tolist(),
        "accelerations": "derivative of the filtered velocities (central differences)",
        "segments": len(fit_parts) + len(check_parts),
        "segments_left_out": [list(s) for s in fit_dropped + check_dropped],
        "fit_rate": rate / step,
        "split_time": float(split_at) if settings.validate > 0 else None,
    }
    return Prepared(fit, validation, rate, step, report)


def velocity_disagreement(parts: list) -> np.ndarray | None:
    """Per joint, RMS(logged velocity - derivative of the positions) / RMS(derivative) over
    the parts in use (both filtered), 0 for a joint that does not move; None when the log
    has no velocities.
    """
    if not parts or parts[0].derivative is None:
        return None
    difference = sum(((p.dq - p.derivative)[p.inner()] ** 2).sum(axis=0) for p in parts)
    speed = sum((p.derivative[p.inner()] ** 2).sum(axis=0) for p in parts)
    count = sum(len(p.inner()) for p in parts)
    moving = speed > count * STILL_SPEED**2
    return np.where(moving, np.sqrt(difference / np.where(moving, speed, 1.0)), 0.0)


def _prior_x(robot: Robot, columns: Columns, samples: Samples) -> tuple[np.ndarray, ...]:
    """Prior mean, standard deviation and lower bound of the other unknowns: the URDF's
    armature, damping and friction (offset 0), each with a deviation as large as the
    joint's RMS torque (divided by its RMS speed or acceleration).
    """
    torque = np.sqrt(np.mean(samples.tau**2, axis=0)) + 1e-9
    speed = np.sqrt(np.mean(samples.dq**2, axis=0)) + 1e-9
    acceleration = np.sqrt(np.mean(samples.ddq**2, axis=0)) + 1e-9
    values = {
        "armature": (np.asarray(robot.model.armature), torque / acceleration),
        "viscous": (robot.damping, torque / speed),
        "coulomb": (robot.coulomb_friction, torque),
        "offset": (np.zeros(robot.nv), torque),
    }
    mean = np.array([values[term][0][j] for term, j in columns.kinds])
    scale = np.array([values[term][1][j] for term, j in columns.kinds])
    lower = np.array([-np.inf if term == "offset" else 0.0 for term, _ in columns.kinds])
    return mean, scale, lower


class _Linear:
    """Linear least squares with the prior on the fit's samples (no consistency): the first
    fit, which gives the weights, the sign widths and the start of the consistent one.
    """

    def __init__(self, robot: Robot, fit: Samples, nominal: Model, prior: float):
        self.robot, self.fit, self.nominal = robot, fit, nominal
        n = robot.dynamics_regressor.n_inertial
        self.scales = prior * robot.dynamics_regressor.parameter_scales()[:n]

    def __call__(self, columns: Columns, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """z = [pi; x] and the per-joint RMS of the unweighted residual."""
        fit = self.fit
        full = np.concatenate((fit.Y, columns.matrix(fit.dq, fit.ddq)), axis=2)
        A = (full * weights[None, :, None]).reshape(-1, full.shape[2])
        b = (fit.tau * weights[None, :]).reshape(-1)
        mean, scale, _ = _prior_x(self.robot, columns, fit)
        prior_mean = np.concatenate((self.nominal.standard, mean))
        prior_std = np.concatenate((self.scales, scale))
        M = np.vstack((A, np.diag(1.0 / prior_std)))
        rhs = np.concatenate((b, prior_mean / prior_std))
        norms = np.linalg.norm(M, axis=0)
        norms[norms == 0] = 1.0
        z = np.linalg.lstsq(M / norms, rhs, rcond=None)[0] / norms
        return z, np.sqrt(np.mean((fit.tau - full @ z) ** 2, axis=0))


def weighted(fit: Samples, columns: Columns, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The weighted rows A (n k, 10 nb + len(x)) and torques b (n k,)."""
    full = np.concatenate((fit.Y, columns.matrix(fit.dq, fit.ddq)), axis=2)
    A = (full * weights[None, :, None]).reshape(-1, full.shape[2])
    return A, (fit.tau * weights[None, :]).reshape(-1)


def consistent_fit(
    robot: Robot,
    prepared: Prepared,
    columns: Columns,
    weights: np.ndarray,
    links: list[LinkInertia],
    fixed: np.ndarray,
    settings: LogIdentificationSettings,
    x_start: np.ndarray,
) -> Fit:
    """The consistent fit of ``columns``' model on the weighted samples, with standard
    deviations from its covariance, its residual variance and the number of samples that
    are independent after the low-pass (two per cut-off period).
    """
    fit = prepared.fit
    A, b = weighted(fit, columns, weights)
    mass_floor = MASS_FLOOR * float(np.mean([link.nominal[0] for link in links] or [1.0]))
    prior_scales = np.array(
        [settings.prior * link.scales(mass_floor, RADIUS_FLOOR) for link in links]
    ).reshape(-1, 10)
    x_mean, x_scale, x_lower = _prior_x(robot, columns, fit)
    problem = Problem(
        compress(A, b), links, fixed, prior_scales, x_mean, x_scale, np.isfinite(x_lower)
    )
    solution = solve(problem, x_start)
    n_links = 10 * len(links)
    x = solution.z[n_links:]
    residual = A @ np.concatenate((solution.standard, x)) - b
    variance = float(residual @ residual) / max(A.shape[0] - solution.z.size, 1)
    correlated = max(1.0, (prepared.rate / prepared.step) / (2.0 * settings.cutoff))
    scales = np.concatenate((prior_scales.reshape(-1), x_scale))
    covariance = solution.covariance(variance * correlated, scales)
    link_std = np.array(
        [
            physical_std(solution.link(i), covariance[10 * i : 10 * i + 10, 10 * i : 10 * i + 10])
            for i in range(len(links))
        ]
    ).reshape(-1, 10)
    x_std = np.sqrt(np.maximum(np.diag(covariance)[n_links:], 0.0))
    return Fit(Model(solution.standard, x, columns), solution, link_std, x_std)


def identify_log(
    robot: Robot,
    log: RobotLog,
    settings: LogIdentificationSettings | None = None,
    hold: dict[str, float] | None = None,
) -> LogIdentification:
    """Identify ``robot`` from ``log`` (see the module); ``hold``: positions [rad or m] of
    joints the log does not name (default their q0).

    Raises:
        InputError: columns that name no joint of the robot, a log too short for its
            unknowns (the message says how long it must be), or a held-out part too short.

    """
    settings = settings or LogIdentificationSettings()
    matched = match(robot, log, hold)
    robot = matched.robot
    prepared = prepare(matched, settings)
    fit = prepared.fit
    links, fixed, massless = identified_links(robot)
    base = robot.base_parameters()
    speeds = np.sqrt(np.mean(fit.dq**2, axis=0)) if len(fit) else np.zeros(robot.nv)
    still = frozenset(int(j) for j in np.flatnonzero(speeds < STILL_SPEED))

    def columns_of(friction: str, widths: np.ndarray, armature: bool = True) -> Columns:
        return friction_columns(robot, friction, widths, armature, still)

    columns = columns_of(settings.friction, np.full(robot.nv, settings.sign_width or 0.0))
    unknowns = base.rank + len(columns.names)
    needed = math.ceil(ROWS_PER_UNKNOWN * unknowns / robot.nv)
    if len(fit) < needed:
        fit_rate = prepared.rate / prepared.step
        raise InputError(
            f"{log.source}: the fit part gives {len(fit)} samples at {fit_rate:g} Hz after "
            f"filtering; {unknowns} unknowns ({base.rank} base parameters, "
            f"{len(columns.names)} friction) need at least {needed} "
            f"({needed / fit_rate + 2 / settings.cutoff:.3g} s of log before the held-out "
            f"{settings.validate:.0%}, with the filter's ends): record a longer log"
        )
    nominal = nominal_model(robot)
    linear = _Linear(robot, fit, nominal, settings.prior)
    floor = 1e-9 * (1.0 + float(np.abs(fit.tau).max()))
    spread = linear(columns, np.ones(robot.nv))[1]
    if settings.sign_width is None and "coulomb" in FRICTION_MODELS[settings.friction]:
        trials = [
            linear(
                columns_of(settings.friction, np.full(robot.nv, w)), 1.0 / np.maximum(spread, floor)
            )[1]
            for w in SIGN_WIDTHS
        ]
        widths = np.array(SIGN_WIDTHS)[np.argmin(np.array(trials), axis=0)]
        columns = columns_of(settings.friction, widths)
        spread = linear(columns, np.ones(robot.nv))[1]
    weights = 1.0 / np.maximum(spread, floor)
    z, spread = linear(columns, weights)
    weights = 1.0 / np.maximum(spread, floor)
    n_inertial = robot.dynamics_regressor.n_inertial
    identified = consistent_fit(
        robot, prepared, columns, weights, links, fixed, settings, z[n_inertial:]
    )
    urdf_columns = columns_of("viscous-coulomb", np.zeros(robot.nv), armature=False)
    if urdf_columns.names == columns.names and not np.any(columns.widths):
        exported = identified
    else:
        z_urdf = linear(urdf_columns, weights)[0]
        exported = consistent_fit(
            robot, prepared, urdf_columns, weights, links, fixed, settings, z_urdf[n_inertial:]
        )
    A, b = weighted(fit, columns, weights)
    data, least = _data_report(robot, columns, A, b, nominal)
    return LogIdentification(
        matched,
        settings,
        links,
        massless,
        identified,
        exported,
        least,
        nominal,
        fit,
        prepared.validation,
        prepared.report,
        data,
    )


def _data_report(robot: Robot, columns: Columns, A, b, nominal: Model) -> tuple[dict, Model]:
    """Counts, the columns the data does not identify, the condition number of the others
    (scaled to unit norm), and the plain weighted least squares on them, from the weighted
    data A (rows, 10 nb + x), b.
    """
    import scipy.linalg

    base = robot.base_parameters()
    n_inertial = robot.dynamics_regressor.n_inertial
    inertial_base = [int(i) for i in base.independent if i < n_inertial]
    keep = np.concatenate((inertial_base, np.arange(n_inertial, A.shape[1]))).astype(int)
    base_names = base.names()
    names = [base_names[k] for k, i in enumerate(base.independent) if i < n_inertial]
    names += columns.names
    W = A[:, keep]
    norms = np.linalg.norm(W, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    _, R, order = scipy.linalg.qr(W / scale, mode="economic", pivoting=True)
    pivots = np.abs(np.diag(R)) / max(abs(R[0, 0]), np.finfo(float).tiny)
    rank = int(np.sum(pivots > IDENTIFIED_PIVOT))
    chosen = np.sort(order[:rank])
    singular = np.linalg.svd((W / scale)[:, chosen], compute_uv=False)
    z = np.zeros(W.shape[1])
    z[chosen] = np.linalg.lstsq((W / scale)[:, chosen], b, rcond=None)[0] / scale[chosen]
    n_base = len(inertial_base)
    standard = np.zeros(n_inertial)
    standard[inertial_base] = z[:n_base]  # Y[:, independent] pi_b reproduces Y_b pi_b
    least = Model(standard, z[n_base:], columns)
    padding = np.zeros(base.n_standard - n_inertial)
    completed = base.standard(
        base.base(np.concatenate((standard, padding))), np.concatenate((nominal.standard, padding))
    )[:n_inertial]
    kinematics = robot.model if robot.mimic is None else robot.mimic.free
    bodies = list(kinematics.names)[1:]
    inconsistent = [
        bodies[i] for i, v in enumerate(smallest_eigenvalue(completed.reshape(-1, 10))) if v <= 0
    ]
    return (
        {
            "base_parameter_count": int(base.rank),
            "condition_number": float(singular[0] / singular[-1]) if singular[-1] > 0 else None,
            "unidentified": [names[i] for i in sorted(order[rank:])],
            "least_squares_consistent": not inconsistent,
            "least_squares_inconsistent": inconsistent,
        },
        least,
    )
