"""Fuzz suite: any input ends in a clean pinadapt error naming the problem, or a right answer.

Each example runs in a fresh subprocess with a timeout and a 4 GiB memory cap
(:mod:`fuzzing`), so a hang or a crash fails the test instead of stalling it. Properties over
URDF mutations (numbers, vectors, structure) of the 2-link arm, the laws' gains, the run size,
``pinadapt run`` options, output folders, sweep counts and Ctrl-C.

Profiles (environment variable PINADAPT_FUZZ_PROFILE): ``fast`` (default, in ``make test``:
the known failures of the campaign plus one drawn example per property, derandomised) and
``long`` (``make fuzz``: 100 drawn examples per property, more Ctrl-C cases).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import pytest
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from fuzzing import (
    GOOD,
    PROFILE,
    judge_api,
    judge_cli,
    judge_urdf,
    pinadapt_command,
    run,
    run_api,
    strict_json,
)

settings.register_profile(
    "fuzz-fast",
    max_examples=1,
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=list(HealthCheck),
)
settings.register_profile(
    "fuzz-long",
    max_examples=100,
    deadline=None,
    database=None,
    print_blob=True,
    suppress_health_check=list(HealthCheck),
)
FUZZ = settings.get_profile(f"fuzz-{PROFILE}")
LONG = PROFILE == "long"

TWO_LINK = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="2000" velocity="20"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0 0.5 0" rpy="0 0 0"/><mass value="10"/>
      <inertia ixx="0.833" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.833"/></inertial>
    <visual><origin xyz="0 0.5 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="1.0"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="2000" velocity="20"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0.5 0" rpy="0 0 0"/><mass value="5"/>
      <inertia ixx="0.416" ixy="0" ixz="0" iyy="0.00625" iyz="0" izz="0.416"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""

# --- URDF mutations ----------------------------------------------------------------------------

NASTY = ["10 ", " 10", "1_0", "\u0661\u0660", "1e308", "-1e308", "nan", "inf", "-inf", "-0", "",
         "0x10", "1,5", "1e-320", "1e400", "abc", "10\t", "1d3", "0", "-1", "1e9"]  # fmt: skip
number_text = st.one_of(
    st.sampled_from(NASTY),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(alphabet="0123456789 _.-+eE", max_size=6),
)
vector_text = st.one_of(
    st.sampled_from(["0", "0 0", "0 0 0 0", "nan 0 0", "1e308 1e308 0", "0,0,0", "", "a b c"]),
    st.lists(number_text, min_size=1, max_size=4).map(" ".join),
)
SCALAR_SITES = [
    ("link[@name='link1']/inertial/mass", "value", ["mass", "link1"]),
    ("link[@name='link2']/inertial/inertia", "ixx", ["ixx", "inertia", "link2"]),
    ("link[@name='link1']/inertial/inertia", "ixy", ["ixy", "inertia", "link1"]),
    ("joint[@name='joint1']/limit", "lower", ["lower", "limit", "joint1"]),
    ("joint[@name='joint2']/limit", "effort", ["effort", "limit", "joint2"]),
    ("joint[@name='joint1']/dynamics", "damping", ["damping", "joint1"]),
]
VECTOR_SITES = [
    ("joint[@name='joint2']/origin", "xyz", ["origin", "xyz", "joint2"]),
    ("joint[@name='joint1']/origin", "rpy", ["origin", "rpy", "joint1"]),
    ("link[@name='link1']/inertial/origin", "xyz", ["origin", "xyz", "link1"]),
    ("joint[@name='joint1']/axis", "xyz", ["axis", "joint1"]),
]


def mutate(path: str, attr: str, value: str) -> str:
    root = ET.fromstring(TWO_LINK)
    root.find(path).set(attr, value)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")


def _remove(parent_path: str, child: str):
    return lambda r: r.find(parent_path).remove(r.find(f"{parent_path}/{child}"))


STRUCTURE = {
    "axis without xyz": lambda r: r.find("joint[@name='joint1']/axis").attrib.clear(),
    "empty geometry": lambda r: r.find("link[@name='link1']/visual/geometry").clear(),
    "two masses": lambda r: ET.SubElement(
        r.find("link[@name='link1']/inertial"), "mass", value="20"
    ),
    "no limit": _remove("joint[@name='joint1']", "limit"),
    "lower > upper": lambda r: r.find("joint[@name='joint1']/limit").set("lower", "7"),
    "mass 0 with inertia": lambda r: r.find("link[@name='link1']/inertial/mass").set("value", "0"),
    "no mass": _remove("link[@name='link1']/inertial", "mass"),
    "floating joint": lambda r: r.find("joint[@name='joint1']").set("type", "floating"),
    "orphan link": lambda r: ET.SubElement(r, "link", name="orphan"),
    "link2 massless": lambda r: r.find("link[@name='link2']").remove(
        r.find("link[@name='link2']/inertial")
    ),
}


@settings(FUZZ)
@given(site=st.sampled_from(SCALAR_SITES), value=number_text)
@example(site=SCALAR_SITES[0], value="1e308")
@example(site=SCALAR_SITES[5], value="-1")
@example(site=SCALAR_SITES[0], value="-0")  # a massless body: its COM does not count
def test_urdf_number_is_clean_error_or_model_equals_file(tmp_path_factory, site, value):
    path, attr, hints = site
    outcome = judge_urdf(mutate(path, attr, value), tmp_path_factory.mktemp("u"), hints)
    assert outcome in GOOD, f"{path} {attr}={value!r}: {outcome}"


@settings(FUZZ)
@given(site=st.sampled_from(VECTOR_SITES), value=vector_text)
@example(site=VECTOR_SITES[1], value="0")
def test_urdf_vector_is_clean_error_or_model_equals_file(tmp_path_factory, site, value):
    path, attr, hints = site
    outcome = judge_urdf(mutate(path, attr, value), tmp_path_factory.mktemp("u"), hints)
    assert outcome in GOOD, f"{path} {attr}={value!r}: {outcome}"


@settings(FUZZ)
@given(edit=st.sampled_from(sorted(STRUCTURE)))
@example(edit="axis without xyz")
def test_urdf_structure_is_clean_error_or_model_equals_file(tmp_path_factory, edit):
    root = ET.fromstring(TWO_LINK)
    STRUCTURE[edit](root)
    text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")
    hints = ["link1", "link2", "joint1", "joint2", "orphan", "root", "floating"]
    outcome = judge_urdf(text, tmp_path_factory.mktemp("u"), hints)
    assert outcome in GOOD, f"{edit}: {outcome}"


# --- API --------------------------------------------------------------------------------------

any_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10, 10),
    st.sampled_from([1e308, 1e-308, 1e-320]),
    st.none(),
    st.text(max_size=3),
    st.lists(st.floats(-2, 2), max_size=3),
)


def clearly_invalid_gain(x) -> bool:
    """A gain no reading can accept: not a number, NaN, infinite, <= 0 (lists: either)."""
    if isinstance(x, bool | list):
        return False
    if isinstance(x, str):
        try:
            x = float(x)
        except ValueError:
            return True
    return x is None or not (math.isfinite(x) and x > 0)


@settings(FUZZ)
@given(law=st.sampled_from(["ExponentialLaw", "SlotineLiLaw"]), gain=any_number)
@example(law="ExponentialLaw", gain=1e308)
@example(law="SlotineLiLaw", gain=1e308)
def test_law_gain_is_clean_error_or_finite_run(tmp_path_factory, law, gain):
    code = f"""
    law = pinadapt.{law}({gain!r})
    plant, ctrl, traj = paper_case(law)
    out = pinadapt.simulate(plant, ctrl, traj, duration=0.05, dt=1e-3)
    """
    expect = "error" if clearly_invalid_gain(gain) else "either"
    outcome = judge_api(run_api(code, tmp_path_factory.mktemp("a")), expect, ["gamma", "scale"])
    assert outcome in GOOD, f"{law}({gain!r}): {outcome}"


sizes = st.one_of(st.sampled_from([1e9, 1e-12, 0.05, 1e-3]), st.floats())


@settings(FUZZ)
@given(duration=sizes, dt=sizes)
@example(duration=1e9, dt=1e-3)
@example(duration=0.05, dt=1e-12)
def test_run_size_is_clean_error_or_finite_run(tmp_path_factory, duration, dt):
    d, h = str(duration), str(dt)  # "inf", "nan" as float("inf"), float("nan")
    code = f"""
    plant, ctrl, traj = paper_case("exponential")
    out = pinadapt.simulate(plant, ctrl, traj, duration=float({d!r}), dt=float({h!r}))
    """
    run_ = run_api(code, tmp_path_factory.mktemp("a"))
    outcome = judge_api(run_, "either", ["duration", "dt"])
    assert outcome in GOOD, f"simulate(duration={duration!r}, dt={dt!r}): {outcome}"


API_EDGES = [
    ("pinadapt.load_robot('two_link').with_payload(1.0, None)", ["link"]),
    ("pinadapt.simulate(*paper_case('exponential', initial_parameters=[1e308] * 6), 0.05)", []),
    ("pinadapt.MeasurementNoise(float('inf'), 0.0)", ["noise", "position"]),
]
if LONG:
    API_EDGES += [
        ("pinadapt.load_robot(None)", ["robot", "None"]),
        ("pinadapt.MeasurementNoise(-1.0, 0.0)", ["noise", "position"]),
        ("pinadapt.Scenario(payload_mass=float('nan'))", ["payload_mass"]),
        ("pinadapt.Scenario(seed=-1)", ["seed"]),
        ("pinadapt.Scenario(mass_scale=0)", ["mass_scale"]),
        ("pinadapt.load_robot('two_link').with_scaled_inertia('x')", ["scale"]),
    ]


@pytest.mark.parametrize("call, hints", API_EDGES, ids=[c for c, _ in API_EDGES])
def test_api_edge_cases(tmp_path, call, hints):
    outcome = judge_api(run_api(f"out = {call}", tmp_path), "either", hints)
    assert outcome in GOOD, f"{call}: {outcome}"


# --- CLI ---------------------------------------------------------------------------------------

RUN_OPTIONS = ["--duration", "--dt", "--amplitude", "--payload-mass", "--payload-time",
               "--mass-scale", "--noise-position", "--noise-velocity", "--K", "--Lambda",
               "--viscous", "--coulomb", "--friction-scale", "--frequency"]  # fmt: skip
option_value = st.one_of(
    st.sampled_from(["nan", "inf", "-1", "0", "1e308", "1e9", "1e-12", "abc", "", "1,2", "1,2,3"]),
    st.floats().map(repr),
)
VECTORS = ("--K", "--Lambda", "--viscous", "--coulomb")


def option_clearly_invalid(option: str, value: str) -> bool:
    """A value of ``pinadapt run OPTION`` that must be refused (two_link: nv = 2)."""
    parts = value.split(",") if option in VECTORS else [value]
    if len(parts) not in (1, 2):
        return True
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return True
    if not all(math.isfinite(x) for x in values):
        return True
    if option in ("--amplitude",):
        return False
    if option in ("--payload-mass", "--payload-time", "--noise-position", "--noise-velocity",
                  "--viscous", "--coulomb", "--friction-scale"):  # fmt: skip
        return any(x < 0 for x in values)
    return any(x <= 0 for x in values)


@settings(FUZZ)
@given(option=st.sampled_from(RUN_OPTIONS), value=option_value)
@example(option="--viscous", value="1e9")
@example(option="--coulomb", value="1e308")  # its one-step chatter overflows: refused, named
@example(option="--noise-position", value="1e308")  # 2a overflows: refused naming it
@example(option="--friction-scale", value="333212.0")  # above the sub-step cap
def test_run_option_is_clean_error_or_finite_run(tmp_path_factory, option, value):
    tmp = tmp_path_factory.mktemp("c")
    args = ["run", "--robot", "two_link", "--out", "o", "--no-figures", f"{option}={value}"]
    if option != "--duration":
        args += ["--duration", "0.05"]
    name = option.strip("-")
    hints = [name, name.replace("-", "_")]
    if option in ("--viscous", "--coulomb", "--friction-scale"):
        hints.append("friction of joint")  # the plant names the joint's resulting friction
    expect = "error" if option_clearly_invalid(option, value) else "either"
    outcome = judge_cli(run(pinadapt_command() + args, tmp), expect, hints)
    if outcome == "ok-equal":
        problem = strict_json(tmp / "o" / "metrics.json")
        outcome = f"silent-wrong (metrics.json: {problem})" if problem else outcome
    assert outcome in GOOD, f"pinadapt {' '.join(args)}: {outcome}"


SWEEP = ["sweep", "--duration", "0.05", "--no-progress"]
CLI_EDGES = [
    (["run", "--robot", "two_link", "--duration", "0.05", "--out", "f"], ["'f'"]),
    (["run", "--robot", "two_link", "--duration", "0.05", "--out", "f/sub"], ["f/sub"]),
    (["run", "--robot", "two_link", "--duration", "0.05", "--out", "/dev/null"], ["/dev/null"]),
    ([*SWEEP, "--workers", "-1", "--out", "s"], ["workers"]),
    ([*SWEEP, "--seeds", "0", "--workers", "1", "--out", "s"], ["seeds"]),
]
if LONG:
    CLI_EDGES += [
        (["reproduce", "--out", "f"], ["'f'"]),
        (["run", "--robot", "two_link", "--duration", "0.05", "--html", "."], ["html"]),
        ([*SWEEP, "--seeds", "1000000000000", "--out", "s"], ["seeds"]),
        (["run", "--robot", "two_link", "--duration", "0.05", "--out", "n" * 300], ["cannot"]),
        ([*SWEEP, "--out", "f/sub"], ["f/sub"]),
        ([*SWEEP, "--payload-mass", "-1", "--workers", "1", "--out", "s"], ["payload_mass"]),
        (["run", "--robot", "two_link", "--duration", "1e9"], ["duration"]),
        (["run", "--robot", "two_link", "--duration", "0.05", "--mass-scale", "1e308"], ["mass"]),
        (["run", "--robot", "two_link", "--friction", "urdf", "--viscous", "1e308"], ["joint"]),
    ]


@pytest.mark.parametrize("args, hints", CLI_EDGES, ids=[" ".join(a) for a, _ in CLI_EDGES])
def test_cli_edge_cases_are_clean_errors_before_any_work(tmp_path, args, hints):
    (tmp_path / "f").write_text("a file")
    result = run(pinadapt_command() + args, tmp_path, timeout=20)
    outcome = judge_cli(result, "error", hints)
    assert outcome == "clean-error", f"pinadapt {' '.join(args)}: {outcome}"


# --- Ctrl-C ------------------------------------------------------------------------------------

LAWS3 = ["--law", "exponential", "--law", "slotine-li", "--law", "none"]
INTERRUPTS = [
    # 400 s per law: each law left would take tens of seconds even compiled, so a command that
    # goes on with the other laws fails the bound below; within it, the finished samples of
    # the interrupted law are written (a few seconds on a busy first run).
    # The trigger: a line the command prints on stderr (the Ctrl-C goes 0.5 s after it, at
    # any load), or (wall seconds, None), or (None, CPU seconds of the command itself). A
    # fixed CPU time once landed before the first law started on a loaded machine (CI).
    ("run, 3 laws", ["run", "--robot", "two_link", *LAWS3, "--duration", "400", "--out", "o",
                     "--no-figures"], "running law", "o/metrics.json"),  # when it says so
]  # fmt: skip
if LONG:
    # Sweeps of 16 runs of 40 s (about 2.5 s each compiled): the Ctrl-C lands mid-sweep.
    INTERRUPTS += [
        ("sweep, 2 workers", ["sweep", "--workers", "2", "--seeds", "8", "--duration", "40",
                              "--no-progress", "--out", "s"], (8.0, None), "s/sweep.csv"),
        ("sweep, 1 worker", ["sweep", "--workers", "1", "--seeds", "8", "--duration", "40",
                             "--no-progress", "--out", "s"], (8.0, None), "s/sweep.csv"),
        # reproduce takes ~3 CPU s after its imports: at 2 CPU s, in a case or the figures.
        ("reproduce", ["reproduce", "--out", "r"], (None, 2.0), "r/metrics.json"),
    ]  # fmt: skip


@pytest.mark.parametrize("label, args, after, kept", INTERRUPTS, ids=[i[0] for i in INTERRUPTS])
def test_ctrl_c_stops_the_command_keeps_finished_results_one_line(
    tmp_path, label, args, after, kept
):
    command = pinadapt_command() + args
    if isinstance(after, str):  # a line the command prints: sent at that point, at any load
        result = run(command, tmp_path, timeout=90, interrupt_on=after)
    else:
        wall, cpu = after
        result = run(command, tmp_path, timeout=90, interrupt_after=wall, interrupt_cpu=cpu)
    assert result["after_sigint"] is not None, f"{label}: finished before Ctrl-C"
    assert not result["timed_out"], f"{label}: still running after Ctrl-C"
    assert result["after_sigint"] < 15, f"{label}: went on {result['after_sigint']:.1f} s"
    assert result["rc"] == 130, f"{label}: exit {result['rc']}"
    lines = [line for line in result["stderr"].splitlines() if line.strip()]
    lines = [
        line for line in lines if not line.startswith(("pinadapt: warning", "pinadapt: running"))
    ]
    assert len(lines) == 1 and lines[0].startswith("pinadapt: interrupted"), result["stderr"]
    assert (tmp_path / kept).exists(), f"{label}: {kept} (finished work) not written"
    if kept.endswith(".json"):
        assert strict_json(tmp_path / kept) is None


@pytest.mark.skipif(not LONG, reason="long profile: loads every listed robot")
def test_robots_lists_only_loadable_robots(tmp_path):
    result = run(pinadapt_command() + ["robots", "--details"], tmp_path, timeout=600)
    refused = [line.split()[0] for line in result["stdout"].splitlines() if "cannot be" in line]
    assert result["rc"] == 0 and not refused, f"listed but refused: {refused}"
