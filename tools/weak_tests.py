"""Put back each bug the mended tests of issues 15 and 29 are about; check that its test fails.

Each case edits one source line (restored afterwards) and runs one test, which must fail,
with the compiled period off (``PINADAPT_COMPILED=0``: the Python code is what is edited).
Do not run it beside ``make mutation``: the edits are on disk.
Usage: python tools/weak_tests.py  (about a minute; prints one line per case)
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "pinadapt"

#: Two lines of the closed loop's period (the record of the estimates moves after them).
MEASURE = "q_meas, dq_meas = (q, dq) if noise is None else _measure(robot, q, dq, noise, rng)"
STEP = "tau = controller.step_unchecked(q_meas, dq_meas, q_des, dq_des, ddq_des, dt)"

# (file, original text, buggy text, test)
CASES = [
    (
        "controller/adaptive.py",
        'make_law(chosen if adapt_friction else "none")',
        "make_law(chosen)",
        "tests/test_controller.py::test_no_friction_adaptation_keeps_beta",
    ),
    (
        "controller/adaptive.py",
        "chosen = friction_law if friction_law is not None else law",
        "chosen = law",
        "tests/test_controller.py::test_a_different_friction_law_runs_beside_the_parameter_law",
    ),
    (
        "controller/period.py",
        "self.A.dot(self._x, self._y)",
        "self.A.dot(self._x)",
        "tests/test_controller.py::test_full_gains_and_smooth_sign_over_several_steps",
    ),
    (
        "controller/period.py",
        "sign(dq_r, self.sign_width, out=self._Yx_sign)",
        "sign(dq_r, None, out=self._Yx_sign)",
        "tests/test_controller.py::test_full_gains_and_smooth_sign_over_several_steps",
    ),
    (
        "controller/adaptive.py",
        "if self.regressor.nv != nv:",
        "if False:",
        "tests/test_controller.py::test_default_law_describe_and_regressor_size_check",
    ),
    (
        "controller/adaptive.py",
        'law: str | EstimationLaw = "exponential",',
        'law: str | EstimationLaw = "slotine-li",',
        "tests/test_controller.py::test_default_law_describe_and_regressor_size_check",
    ),
    (
        "laws/exponential.py",
        "self._two_c = 2.0 * scale",
        "self._two_c = 2.0 / scale",
        "tests/test_laws.py::test_exponential_scalar_scale_update_is_its_closed_form",
    ),
    (
        "model/regressor.py",
        'names += [f"{joint}.armature"',
        'names = [f"{joint}.armature"',
        "tests/test_regressor.py::test_armature_enters_the_parameters_and_the_mass_matrix",
    ),
    (
        "model/regressor.py",
        "np.subtract(first, second, first)",
        "np.add(first, second, first)",
        "tests/test_regressor.py::test_mdot_minus_2c_is_skew_along_a_trajectory",
    ),
    (
        "sim/plant.py",
        "if t >= start - 1e-12:",
        "if t > start:",
        "tests/test_plant.py::test_payload_switches_the_model_at_its_time",
    ),
    (
        "sim/plant.py",
        "np.abs(v) @ self._ones < DIVERGED_SPEED",
        "np.abs(v).max() < DIVERGED_SPEED",
        "tests/test_plant.py::test_divergence_is_reported",
    ),
    (
        "sim/closed_loop.py",
        "pi_out[k] = controller.parameter_estimate  # the estimates this period uses\n"
        "                beta_out[k] = controller.friction_estimate\n"
        f"                {MEASURE}\n"
        f"                {STEP}",
        f"{MEASURE}\n                {STEP}\n"
        "                pi_out[k] = controller.parameter_estimate\n"
        "                beta_out[k] = controller.friction_estimate",
        "tests/test_simulate.py::test_estimates_recorded_are_those_used",
    ),
    (
        "studies/sweep.py",
        'scenario = with_changes(Scenario(), changes, "sweep setting")',
        "scenario = Scenario(duration=changes['duration'])",
        "tests/test_sweep.py::test_a_robot_case_uses_the_default_scenario",
    ),
    (
        "output/figures.py",
        "adaptive = {name: r for name, r in results.items() if name != BASELINE} or results",
        "adaptive = results",
        "tests/test_plots.py::"
        "test_save_figures_writes_each_figure_once_and_the_baseline_only_in_comparisons",
    ),
    (
        "controller/period.py",
        "tau += self.K @ sigma",
        "tau -= self.K @ sigma",
        "tests/test_controller.py::test_the_torque_is_the_model_plus_K_sigma_on_every_gain_path",
    ),
]


def main() -> int:
    """Run every case; exit status 1 when a test passes with its bug in place."""
    missed = 0
    for file, original, buggy, test in CASES:
        path = SRC / file
        text = path.read_text()
        if text.count(original) != 1:
            print(f"SOURCE CHANGED  {file}: {original!r} not found once")
            missed += 1
            continue
        try:
            path.write_text(text.replace(original, buggy))
            run = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test],
                cwd=ROOT,
                capture_output=True,
                env=os.environ | {"PINADAPT_COMPILED": "0"},  # the Python code is what is edited
            )
        finally:
            path.write_text(text)
        verdict = "fails (good)" if run.returncode == 1 else f"PASSES ({run.returncode})"
        missed += run.returncode != 1
        print(f"{verdict:14s} {test.split('::')[1]}  [{file}: {buggy.strip()[:50]}]", flush=True)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
