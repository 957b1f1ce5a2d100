"""The bad-input suite: one entry per bad input, what it must answer (docs/bad_input.md).

A case is an input (a file made by editing an example, or written out), a command line or a
Python snippet, and the expected answer: the exit code (or exception type), substrings the
message must contain (`msg`: the key or argument named, what was expected) and, for a file, the
text whose line the message must point at (`at`: the message must carry `in.yaml:LINE:`).
`not_msg` lists misleading words the message must not say. Every case also checks that a failed
command leaves nothing behind in its folder (no result, no half-written or temporary file).
To add a case, append a `Case(...)` to the list of its category; `bad_input.py ID` runs it.
"""
import pathlib
from dataclasses import dataclass, field
from typing import Callable, List, Optional

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"

FIG2 = "fig2_mpc_for_tracking.yaml"
FIG1 = "fig1_tracking_mpc.yaml"
PRIMITIVE = "plan_primitive.yaml"
WAYPOINTS = "plan_waypoints.yaml"
REPLANNING = "plan_replanning.yaml"
FLIGHT = "quadrotor_figure_eight.yaml"
CAMPAIGN_QP = "campaigns/qp.yaml"
THEOREM1 = "campaigns/theorem1.yaml"


@dataclass
class Case:
    id: str
    what: str
    argv: List[str] = field(default_factory=list)  # trackmpc (or plot) arguments
    rc: int = 3                       # expected exit code of a command case
    msg: List[str] = field(default_factory=list)  # substrings the message must contain
    at: Optional[str] = None          # the message names in.yaml:LINE: of this input text
    not_msg: List[str] = field(default_factory=list)
    text: Optional[str] = None        # the input file's text (written as input_name)
    edit: Optional[tuple] = None      # (example, [(old, new), ...]): the example, edited
    input_name: str = "in.yaml"
    python: Optional[str] = None      # a Python snippet (a Python case)
    exc: str = "Error"                # the exception a Python case must raise (a base's name)
    plot: bool = False                # run `python3 -m trackmpc.plot ARGS` instead of trackmpc
    setup: List[Callable] = field(default_factory=list)  # called with the folder before
    stream: str = "stderr"            # where the message is looked for (stderr or both)
    timeout: float = 60.0

    def input_text(self):
        if self.text is not None:
            return self.text
        if self.edit is None:
            return None
        example, changes = self.edit
        text = (EXAMPLES / example).read_text()
        for old, new in changes:
            if old not in text:
                raise AssertionError(f"case {self.id}: {old!r} is not in {example}")
            text = text.replace(old, new, 1)
        return text


def edited(example, *changes):
    """(example, changes) for Case.edit: each change an (old, new) pair of text."""
    return (example, list(changes))


def make_file(name, text=""):
    def setup(work):
        (work / name).write_text(text)
    return setup


def make_dir(name, files=()):
    def setup(work):
        (work / name).mkdir(parents=True)
        for f, text in files:
            (work / name / f).write_text(text)
    return setup


def check(cid, what, changes, rc, msg, at=None, example=FIG2, cmd="check", not_msg=(),
          timeout=60.0):
    """A file case: the example edited by changes, given to `trackmpc cmd in.yaml`."""
    return Case(cid, what, [cmd, "in.yaml"], rc, list(msg), at, list(not_msg),
                edit=edited(example, *changes), timeout=timeout)


def scenario(cid, what, old, new, rc, msg, at=..., cmd="check", not_msg=(), timeout=60.0):
    """A case of FIG2 with old replaced by new; at: the new text's line unless given (None: the
    message need not name a line, e.g. a missing top-level key)."""
    return check(cid, what, [(old, new)], rc, msg, new.strip() if at is ... else at,
                 FIG2, cmd, not_msg, timeout)


# --- the command line --------------------------------------------------------------------------
CLI = [
    Case("cli_no_command", "no subcommand", [], 2, ["expected a command", "run", "check"]),
    Case("cli_unknown_command", "unknown subcommand", ["frobnicate"], 2,
         ["unknown command 'frobnicate'", "run"], not_msg=["is required"]),
    Case("cli_unknown_command_help", "UNKNOWN --help must not print the main help and exit 0",
         ["frobnicate", "--help"], 2, ["unknown command 'frobnicate'"]),
    Case("cli_unknown_option", "unknown option of run", ["run", "--bogus", "x.yaml"], 2,
         ["--bogus"]),
    Case("cli_check_missing_argument", "check without its file", ["check"], 2, ["FILE"]),
    Case("cli_plan_missing_argument", "plan without its file", ["plan"], 2, ["PLAN"]),
    Case("cli_demo_unknown_name", "demo --only with an unknown name",
         ["demo", "--only", "no_such_demo"], 2, ["no_such_demo"]),
    Case("cli_demo_out_is_file", "demo --out naming an existing file",
         ["demo", "--only", "fig2", "--out", "f"], 5, ["f/fig2", "Not a directory"],
         setup=[make_file("f")]),
    Case("cli_run_out_is_file", "run --out naming an existing file",
         ["run", "{src}/examples/" + FIG2, "--out", "f"], 5, ["f:", "Not a directory"],
         setup=[make_file("f")]),
    Case("cli_plan_out_is_file", "plan --out naming an existing file",
         ["plan", "{src}/examples/" + PRIMITIVE, "--out", "f"], 5, ["f:", "Not a directory"],
         setup=[make_file("f")]),
    Case("cli_sets_out_is_file", "sets --out naming an existing file",
         ["sets", "{src}/examples/" + FIG2, "--out", "f"], 5, ["f:", "Not a directory"],
         setup=[make_file("f")]),
    Case("cli_out_below_file", "run --out below an existing file",
         ["run", "{src}/examples/" + PRIMITIVE, "--out", "f/sub"], 5, ["f/sub"],
         setup=[make_file("f")]),
    Case("cli_check_directory", "a directory given as the file", ["check", "d"], 3,
         ["d", "is a directory"], not_msg=["empty file"], setup=[make_dir("d")]),
    Case("cli_run_directory", "a directory given to run", ["run", "d"], 3,
         ["d", "is a directory"], not_msg=["empty file"], setup=[make_dir("d")]),
    Case("cli_plan_directory", "a directory given to plan", ["plan", "d"], 3,
         ["d", "is a directory"], not_msg=["empty file"], setup=[make_dir("d")]),
    Case("cli_sets_directory", "a directory given to sets", ["sets", "d"], 3,
         ["d", "is a directory"], not_msg=["empty file"], setup=[make_dir("d")]),
    Case("cli_check_missing_file", "a file that does not exist", ["check", "missing.yaml"], 3,
         ["missing.yaml", "cannot open"]),
    Case("cli_run_missing_file", "run on a file that does not exist", ["run", "missing.yaml"],
         3, ["missing.yaml", "cannot open"]),
    Case("cli_campaign_missing_file", "campaign on a missing file",
         ["campaign", "missing.yaml"], 3, ["missing.yaml"]),
    Case("cli_check_empty_file", "an empty file", ["check", "in.yaml"], 3,
         ["in.yaml:1:1", "empty file"], text=""),
    Case("cli_check_binary_file", "a binary file", ["check", "in.yaml"], 3, ["in.yaml:"],
         text="\x00\x01\x02\x7f{[\n\x00"),
    Case("cli_check_list_top_level", "a YAML list instead of a map", ["check", "in.yaml"], 3,
         ["in.yaml:1:1", "expected a map"], text="- 1\n- 2\n"),
    Case("cli_sets_plan_file", "a plan file given to sets", ["sets", "in.yaml"], 3,
         ["plan file", "trackmpc plan"], edit=edited(PRIMITIVE)),
    Case("cli_plan_scenario_file", "a scenario file given to plan", ["plan", "in.yaml"], 3,
         ["scenario", "trackmpc run"], edit=edited(FIG2)),
    Case("cli_campaign_bad_backend", "campaign --backend with an unknown name",
         ["campaign", "{src}/examples/" + CAMPAIGN_QP, "--backend", "bogus"], 2,
         ["--backend", "bogus"]),
    Case("cli_campaign_scenario_file", "a scenario file given to campaign",
         ["campaign", "in.yaml", "--case", "0"], 3, ["in.yaml:", "campaign"],
         edit=edited(FIG2)),
    Case("cli_demo_examples_missing", "demo --examples naming a missing folder",
         ["demo", "--only", "fig2", "--examples", "nowhere", "--out", "o"], 2,
         ["--examples", "nowhere", "not a folder"]),
]

# --- output paths ------------------------------------------------------------------------------
OUTPUT = [
    scenario("out_name_dotdot", "name escaping out/", "name: fig2_mpc_for_tracking",
             "name: ../../x", 3, ["name:", "'../../x'"], cmd="run"),
    scenario("out_name_empty", "empty name (would write into out/ itself)",
             "name: fig2_mpc_for_tracking", 'name: ""', 3, ["name:", "non-empty"], cmd="run"),
    scenario("out_name_dot", "name '.'", "name: fig2_mpc_for_tracking", 'name: "."', 3,
             ["name:", "'.'"], cmd="run"),
    scenario("out_name_slash", "name with a folder", "name: fig2_mpc_for_tracking",
             "name: a/b", 3, ["name:", "'a/b'"], cmd="run"),
    scenario("out_name_absolute", "absolute name", "name: fig2_mpc_for_tracking",
             "name: /tmp/x", 3, ["name:", "'/tmp/x'"], cmd="run"),
    scenario("out_name_not_string", "name is a list", "name: fig2_mpc_for_tracking",
             "name: [a, b]", 3, ["name:"], cmd="run"),
    check("out_plan_name_dotdot", "plan name escaping out/",
          [("name: plan_primitive", "name: ../x")], 3, ["name:", "'../x'"], "name: ../x",
          PRIMITIVE, "plan"),
    check("out_plan_name_empty", "empty plan name", [("name: plan_primitive", 'name: ""')], 3,
          ["name:", "non-empty"], 'name: ""', PRIMITIVE, "plan"),
    check("out_flight_name_dotdot", "flight name escaping out/",
          [("name: quadrotor_figure_eight", "name: ../../x")], 3, ["name:", "'../../x'"],
          "name: ../../x", FLIGHT, "run"),
    Case("out_campaign_name_dotdot", "campaign name escaping out/",
         ["campaign", "in.yaml", "--case", "0"], 3, ["campaign.name", "'../x'"],
         "name: ../x", edit=edited(CAMPAIGN_QP, ("name: qp", "name: ../x"))),
]

# --- scenario files ----------------------------------------------------------------------------
S = FIG2
SCENARIO = [
    scenario("scen_unknown_top_key", "unknown top-level key", "duration: 60",
             "duration: 60\nhorizon: 3", 3, ["horizon", "unknown key"], at="horizon: 3"),
    scenario("scen_unknown_controller_key", "unknown controller key", "  N: 3",
             "  N: 3\n  horizon: 4", 3, ["controller.horizon", "unknown key"], at="horizon: 4"),
    scenario("scen_N_zero", "N = 0", "  N: 3", "  N: 0", 3, ["controller.N"]),
    scenario("scen_N_negative", "N < 0", "  N: 3", "  N: -2", 3, ["controller.N"]),
    scenario("scen_N_fraction", "N not an integer", "  N: 3", "  N: 2.5", 3,
             ["controller.N", "integer"]),
    scenario("scen_N_text", "N a word", "  N: 3", "  N: three", 3, ["controller.N"]),
    scenario("scen_N_huge", "N = 1e6: refused at set-up with the memory it needs, at once",
             "  N: 3", "  N: 1000000", 4, ["controller.N", "GB"], timeout=10),
    scenario("scen_N_huge_run", "N = 1e6 given to run", "  N: 3", "  N: 1000000", 4,
             ["controller.N", "GB"], cmd="run", timeout=10),
    scenario("scen_Q_negative", "Q not positive definite", "  Q: 1", "  Q: -1", 4,
             ["controller.Q", "positive semidefinite", "-1"]),
    scenario("scen_R_zero", "R = 0", "  R: 1", "  R: 0", 4, ["controller.R", "positive definite"]),
    scenario("scen_Q_shape", "Q of the wrong size", "  Q: 1", "  Q: [[1, 0, 0], [0, 1, 0]]", 3,
             ["controller.Q"]),
    scenario("scen_A_shape", "A not square", "A: [[1, 1], [0, 1]]", "A: [[1, 1]]", 3,
             ["model.A"]),
    scenario("scen_A_ragged", "A with rows of unequal length", "A: [[1, 1], [0, 1]]",
             "A: [[1, 1], [0]]", 3, ["model.A"]),
    scenario("scen_A_nan", "A with NaN", "A: [[1, 1], [0, 1]]", "A: [[.nan, 1], [0, 1]]", 3,
             ["model.A"]),
    scenario("scen_A_inf", "A with inf", "A: [[1, 1], [0, 1]]", "A: [[.inf, 1], [0, 1]]", 3,
             ["model.A"]),
    scenario("scen_A_huge", "A = 1e200: not 'not stabilisable'", "A: [[1, 1], [0, 1]]",
             "A: [[1.0e+200, 1], [0, 1]]", 3, ["model.A", "1e+200"],
             not_msg=["stabilisable"]),
    scenario("scen_B_rows", "B with the wrong number of rows", "B: [[0, 0.5], [1, 0.5]]",
             "B: [[0, 0.5]]", 3, ["model.B"]),
    scenario("scen_C_cols", "C with the wrong number of columns", "C: [[1, 0]]",
             "C: [[1, 0, 0]]", 3, ["model.C"]),
    scenario("scen_sample_time_zero", "sample_time 0", "  C: [[1, 0]]",
             "  C: [[1, 0]]\n  sample_time: 0", 3, ["model.sample_time"],
             at="sample_time: 0"),
    scenario("scen_sample_time_negative", "sample_time < 0", "  C: [[1, 0]]",
             "  C: [[1, 0]]\n  sample_time: -1", 3, ["model.sample_time"],
             at="sample_time: -1"),
    scenario("scen_model_missing", "no model", "model:\n  A: [[1, 1], [0, 1]]\n"
             "  B: [[0, 0.5], [1, 0.5]]\n  C: [[1, 0]]\n", "", 3, ["missing key 'model'"], at=None),
    scenario("scen_duration_huge", "duration 1e300 is too long, not too short",
             "duration: 60", "duration: 1e300", 3, ["duration", "samples"],
             not_msg=["at least one sample"]),
    scenario("scen_duration_tiny", "duration below one sample", "duration: 60",
             "duration: 1.0e-12", 3, ["duration", "sample"]),
    scenario("scen_duration_zero", "duration 0", "duration: 60", "duration: 0", 3,
             ["duration"]),
    scenario("scen_duration_negative", "duration < 0", "duration: 60", "duration: -5", 3,
             ["duration"]),
    scenario("scen_duration_text", "duration a word", "duration: 60", "duration: long", 3,
             ["duration", "number"]),
    scenario("scen_x0_length", "x0 of the wrong length", "x0: [2.91, -1.83]",
             "x0: [2.91, -1.83, 1]", 3, ["plant.x0"]),
    scenario("scen_x0_nan", "x0 NaN", "x0: [2.91, -1.83]", "x0: [.nan, -1.83]", 3,
             ["plant.x0"]),
    scenario("scen_box_min_above_max", "x.min > x.max", "x: {min: -5, max: 5}",
             "x: {min: 5, max: -5}", 3, ["constraints.x", "min <= max"]),
    scenario("scen_box_infinite", "infinite state bounds: rejected by check at the key",
             "x: {min: -5, max: 5}", "x: {min: -.inf, max: .inf}", 4,
             ["constraints.x.min", "finite"]),
    scenario("scen_box_u_infinite", "infinite input bound", "u: {min: -0.3, max: 0.3}",
             "u: {min: -0.3, max: .inf}", 4, ["constraints.u.max", "finite"]),
    scenario("scen_box_length", "u bounds of the wrong length", "u: {min: -0.3, max: 0.3}",
             "u: {min: [-0.3, -0.3, -0.3], max: 0.3}", 3, ["constraints.u.min"]),
    scenario("scen_box_unknown_key", "unknown key in a box", "x: {min: -5, max: 5}",
             "x: {min: -5, max: 5, center: 0}", 3, ["constraints.x.center", "unknown key"]),
    scenario("scen_constraints_empty_set", "an empty constraint set (polytopes): no advice "
             "about keys the parser rejects", "u: {min: -0.3, max: 0.3}",
             "u: {min: -0.3, max: 0.3}\n  polytopes:\n    - {over: x, H: [[1, 0], [-1, 0]], "
             "h: [-1, -1]}", 4, ["constraints", "empty"], at="x: {min: -5, max: 5}",
             not_msg=["constraints.center"]),
    scenario("scen_polytope_shape", "polytope H with the wrong columns",
             "u: {min: -0.3, max: 0.3}", "u: {min: -0.3, max: 0.3}\n  polytopes:\n"
             "    - {over: x, H: [[1, 0, 0]], h: [1]}", 3, ["constraints.polytopes[0].H"],
             at="H: [[1, 0, 0]]"),
    scenario("scen_polytope_over", "polytope over an unknown space",
             "u: {min: -0.3, max: 0.3}", "u: {min: -0.3, max: 0.3}\n  polytopes:\n"
             "    - {over: z, H: [[1, 0]], h: [1]}", 3, ["constraints.polytopes[0].over"],
             at="over: z"),
    scenario("scen_controller_kind", "unknown controller kind", "kind: mpc_for_tracking",
             "kind: mpc_for_everything", 3, ["controller.kind", "mpc_for_everything"]),
    scenario("scen_solver_kind", "unknown solver", "solver: {tolerance: 1.0e-8}",
             "solver: {kind: no_such_solver}", 3, ["controller.solver.kind", "no_such_solver"]),
    scenario("scen_solver_tolerance", "negative tolerance", "solver: {tolerance: 1.0e-8}",
             "solver: {tolerance: -1}", 3, ["controller.solver.tolerance"]),
    scenario("scen_solver_iterations", "max_iterations < 0", "solver: {tolerance: 1.0e-8}",
             "solver: {max_iterations: -5}", 3, ["controller.solver.max_iterations"]),
    scenario("scen_lambda_above_one", "lambda > 1", "lambda: 0.99", "lambda: 1.5", 3,
             ["controller.lambda"]),
    scenario("scen_lambda_zero", "lambda = 0", "lambda: 0.99", "lambda: 0", 3,
             ["controller.lambda"]),
    scenario("scen_terminal_unknown", "unknown terminal kind", "terminal: invariant_set",
             "terminal: magic", 3, ["controller.terminal", "magic"]),
    scenario("scen_offset_cost_kind", "unknown offset cost",
             "offset_cost: {kind: state_quadratic, T_scale: 100}",
             "offset_cost: {kind: cubic, T_scale: 100}", 3, ["controller.offset_cost.kind"]),
    scenario("scen_T_scale_negative", "T_scale < 0",
             "offset_cost: {kind: state_quadratic, T_scale: 100}",
             "offset_cost: {kind: state_quadratic, T_scale: -1}", 3,
             ["controller.offset_cost.T_scale"]),
    scenario("scen_reference_kind", "unknown reference kind", "kind: piecewise_constant",
             "kind: square", 3, ["reference.kind", "square"]),
    scenario("scen_reference_times", "reference times decreasing", "{time: 31, value: -2}",
             "{time: -1, value: -2}", 3, ["reference.steps"]),
    scenario("scen_reference_value_length", "reference value of the wrong length",
             "{time: 31, value: -2}", "{time: 31, value: [-2, 1]}", 3,
             ["reference.steps[1].value"]),
    check("scen_reference_csv_missing", "reference CSV file that does not exist",
          [("reference:\n  kind: piecewise_constant\n  steps:\n    - {time: 0, value: 4.5}\n"
            "    - {time: 31, value: -2}", "reference: {kind: csv, file: nowhere.csv}")], 3,
          ["reference.file", "nowhere.csv"], "nowhere.csv"),
    scenario("scen_estimator_kind", "unknown estimator", "plant:",
             "estimator: {kind: particle}\nplant:", 3, ["estimator.kind", "particle"],
             at="estimator:"),
    scenario("scen_plant_unknown_key", "unknown plant key", "  x0: [2.91, -1.83]",
             "  x0: [2.91, -1.83]\n  mass: 3", 3, ["plant.mass", "unknown key"], at="mass: 3"),
    scenario("scen_noise_negative", "negative noise", "  x0: [2.91, -1.83]",
             "  x0: [2.91, -1.83]\n  noise: {process: -1}", 3, ["plant.noise.process"],
             at="noise:"),
    scenario("scen_sets_horizon_zero", "sets horizon 0", "horizons: [3]", "horizons: [0]", 3,
             ["sets.horizons"]),
    scenario("scen_sets_reference_length", "sets reference of the wrong length",
             "references: [-2, 4.5]", "references: [[-2, 1]]", 3, ["sets.references"]),
    scenario("scen_expect_unknown", "unknown expectation", "duration: 60",
             "duration: 60\nexpect: {speed: {max: 1}}", 3, ["expect.speed", "unknown key"],
             at="expect:"),
    scenario("scen_expect_range", "expectation with min > max", "duration: 60",
             "duration: 60\nexpect: {failed_steps: {min: 3, max: 1}}", 3,
             ["expect.failed_steps"], at="expect:"),
    scenario("scen_variant_unknown_key", "unknown key in a variant", "duration: 60",
             "duration: 60\nvariants:\n  - {name: a, horizon: 3}", 3, ["variants[0].horizon"],
             at="horizon: 3"),
    scenario("scen_variant_no_name", "variant without a name", "duration: 60",
             "duration: 60\nvariants:\n  - {duration: 3}", 3, ["variants[0]", "name"],
             at="duration: 3"),
    scenario("scen_variant_duplicate", "two variants of one name", "duration: 60",
             "duration: 60\nvariants:\n  - {name: a}\n  - {name: a, duration: 5}", 3,
             ["variants[1].name", "duplicate", "'a'"], at="{name: a, duration: 5}"),
    scenario("scen_variant_model", "a variant changing the model", "duration: 60",
             "duration: 60\nvariants:\n  - {name: a, model: {A: 1}}", 3, ["variants[0].model"],
             at="model: {A: 1}"),
    scenario("scen_variant_bad_Q", "set-up error inside a variant", "duration: 60",
             "duration: 60\nvariants:\n  - {name: bad, controller: {Q: -1}}", 4,
             ["controller.Q", "in variant 'bad'"], at="Q: -1"),
    scenario("scen_yaml_syntax", "YAML syntax error (unclosed bracket)", "A: [[1, 1], [0, 1]]",
             "A: [[1, 1], [0, 1]", 3, ["YAML syntax error"], at="B: [[0, 0.5], [1, 0.5]]"),
    scenario("scen_duplicate_key", "a key given twice", "duration: 60",
             "duration: 60\nduration: 30", 3, ["duration"], at="duration: 30"),
    scenario("scen_description_list", "description not a string",
             'description: "MPC for tracking (8), N = 3: r = 4.5 then -2 from x0 = (2.91, -1.83)'
             ' (seed Fig. 2)"', "description: [a, b]", 3, ["description"]),
    scenario("scen_kind_unknown", "unknown file kind", "name: fig2_mpc_for_tracking",
             "name: fig2_mpc_for_tracking\nkind: submarine", 3, ["kind", "submarine"],
             at="kind: submarine"),
    scenario("scen_plan_key_in_scenario", "a plan key in a scenario", "duration: 60",
             "duration: 60\nvehicle: {f_min: 5}", 3, ["vehicle", "unknown key"],
             at="vehicle:"),
    scenario("scen_preview_bad", "preview an integer other than N", "lambda: 0.99",
             "lambda: 0.99\n  preview: 7\n  Q_preview: 1", 3, ["controller.preview", "N = 3"],
             at="preview: 7"),
]

# --- plan files --------------------------------------------------------------------------------
def plan(cid, what, example, old, new, rc, msg, at=..., cmd="plan", not_msg=(), timeout=60.0):
    return check(cid, what, [(old, new)], rc, msg, new.strip() if at is ... else at,
                 example, cmd, not_msg, timeout)


PLAN = [
    plan("plan_waypoint_huge", "waypoint 1e300: not finite, rejected", WAYPOINTS,
         "[2, 0, 1.5]", "[1e300, 0, 1.5]", 4, ["waypoints.points", "waypoint 1", "not finite"],
         at="- [0, 0, 1]"),
    plan("plan_waypoint_nan", "waypoint NaN", WAYPOINTS, "[2, 0, 1.5]", "[.nan, 0, 1.5]", 3,
         ["waypoints.points"]),
    plan("plan_waypoint_length", "waypoint with 2 coordinates", WAYPOINTS, "[2, 0, 1.5]",
         "[2, 0]", 3, ["waypoints.points"]),
    plan("plan_one_waypoint", "a single waypoint", WAYPOINTS,
         "    - [2, 0, 1.5]\n    - [2, 2, 2]\n    - [0, 2, 1.5]\n    - [0, 0, 1]\n", "", 3,
         ["waypoints.points", "at least 2"], at="- [0, 0, 1]"),
    plan("plan_durations_count", "durations of the wrong count", WAYPOINTS,
         "durations: [2, 2, 2, 2]", "durations: [2, 2]", 3, ["waypoints.durations"]),
    plan("plan_durations_negative", "negative duration", WAYPOINTS, "durations: [2, 2, 2, 2]",
         "durations: [2, -2, 2, 2]", 3, ["waypoints.durations"]),
    plan("plan_order_zero", "order 0", WAYPOINTS, "order: 4", "order: 0", 3,
         ["waypoints.order"]),
    plan("plan_order_ten", "order 10", WAYPOINTS, "order: 4", "order: 10", 3,
         ["waypoints.order"]),
    plan("plan_sample_time_tiny", "sample_time 1e-9 over 8 s: refused with its size",
         WAYPOINTS, "sample_time: 0.02", "sample_time: 1.0e-9", 3, ["sample_time", "samples"],
         timeout=10),
    plan("plan_fmin_above_fmax", "f_min > f_max", WAYPOINTS, "f_min: 5", "f_min: 50", 3,
         ["vehicle.f_max", "f_min = 50"], at="f_max: 30"),
    plan("plan_fmax_negative", "f_max < 0", WAYPOINTS, "f_max: 30", "f_max: -30", 3,
         ["vehicle.f_max"]),
    plan("plan_omega_zero", "omega_max 0", WAYPOINTS, "omega_max: 20", "omega_max: 0", 3,
         ["vehicle.omega_max"]),
    plan("plan_vehicle_unknown", "unknown vehicle key", WAYPOINTS, "v_max: 5",
         "v_max: 5\n  wings: 2", 3, ["vehicle.wings", "unknown key"], at="wings: 2"),
    plan("plan_kind_unknown", "unknown plan kind", WAYPOINTS, "kind: waypoints", "kind: spline",
         3, ["kind", "spline"]),
    plan("plan_kind_section_mismatch", "kind primitive with a waypoints section", WAYPOINTS,
         "kind: waypoints", "kind: primitive", 3, ["waypoints", "not used by a 'primitive' plan"],
         at="  points:"),
    plan("plan_primitive_duration_zero", "primitive duration 0", PRIMITIVE, "duration: 1.0",
         "duration: 0", 3, ["primitive.duration"]),
    plan("plan_primitive_duration_huge", "primitive duration 1e300", PRIMITIVE,
         "duration: 1.0", "duration: 1.0e+300", 3, ["primitive.duration"], timeout=10),
    plan("plan_primitive_position_length", "start position of 2 entries", PRIMITIVE,
         "position: [0, 0, 2]", "position: [0, 0]", 3, ["primitive.start.position"]),
    plan("plan_primitive_end_empty", "primitive end without keys", PRIMITIVE,
         "end: {position: [1, 0, 1], velocity: [0, 0, 1], acceleration: [0, 9.81, 0]}",
         "end: {}", 3, ["primitive.end"]),
    plan("plan_primitive_end_huge", "end position 1e300", PRIMITIVE,
         "end: {position: [1, 0, 1]", "end: {position: [1.0e+300, 0, 1]", 3,
         ["primitive.end.position"], at="end:"),
    plan("plan_min_section_zero", "min_section 0", PRIMITIVE, "min_section: 0.02",
         "min_section: 0", 3, ["min_section"]),
    plan("plan_arena_inverted", "arena lower above upper", REPLANNING,
         "arena: {lower: [-4, -3, 0], upper: [4, 3, 3]}",
         "arena: {lower: [4, 3, 3], upper: [-4, -3, 0]}", 3, ["environment.arena"]),
    plan("plan_replan_duration_tiny", "replanning duration 1e-12 (crashed): refused",
         REPLANNING, "  duration: 4", "  duration: 1.0e-12", 3,
         ["replanning.duration", "sample_time"]),
    plan("plan_replan_duration_tiny_check", "replanning duration 1e-12 in check", REPLANNING,
         "  duration: 4", "  duration: 1.0e-12", 3, ["replanning.duration"], cmd="check"),
    plan("plan_replan_period_tiny", "replanning period 1e-6: refused before running",
         REPLANNING, "period: 0.1", "period: 1.0e-6", 3, ["replanning.period", "sample_time"],
         timeout=10),
    plan("plan_replan_period_tiny_check", "replanning period 1e-6 refused by check",
         REPLANNING, "period: 0.1", "period: 1.0e-6", 3, ["replanning.period"], cmd="check"),
    plan("plan_replan_duration_huge", "replanning duration 1e9 s: refused with its size",
         REPLANNING, "  duration: 4", "  duration: 1.0e+9", 3,
         ["replanning.duration", "samples"], timeout=10),
    plan("plan_replan_goal_kind", "unknown goal kind", REPLANNING, "goal: {kind: moving",
         "goal: {kind: teleport", 3, ["replanning.goal.kind", "teleport"], at="goal:"),
    plan("plan_replan_num_durations", "num_durations 0", REPLANNING, "num_durations: 11",
         "num_durations: 0", 3, ["replanning.num_durations"]),
    plan("plan_replan_durations_order", "min_duration > max_duration", REPLANNING,
         "min_duration: 0.5", "min_duration: 5", 3, ["replanning.min_duration"]),
    plan("plan_replan_unknown_key", "unknown replanning key", REPLANNING, "period: 0.1",
         "period: 0.1\n  speed: 3", 3, ["replanning.speed", "unknown key"], at="speed: 3"),
    plan("plan_scenario_key", "a scenario key in a plan", PRIMITIVE, "min_section: 0.02",
         "min_section: 0.02\nmodel: {A: 1}", 3, ["model", "unknown key"], at="model:"),
    plan("plan_run_dispatch_bad", "run on a plan file with a bad key reports the plan key",
         PRIMITIVE, "min_section: 0.02", "min_section: 0.02\nbogus: 1", 3,
         ["bogus", "unknown key"], at="bogus: 1", cmd="run"),
]

# --- campaign files ----------------------------------------------------------------------------
def campaign(cid, what, example, old, new, msg, at=..., rc=3):
    return Case(cid, what, ["campaign", "in.yaml", "--case", "0"], rc, list(msg),
                new.strip() if at is ... else at, edit=edited(example, (old, new)))


CAMPAIGN = [
    campaign("camp_unknown_key", "unknown campaign key", CAMPAIGN_QP, "seed: 1",
             "seed: 1\n  colour: red", ["campaign.colour", "unknown key"], at="colour: red"),
    campaign("camp_cases_negative", "cases < 0", CAMPAIGN_QP, "cases: 100000", "cases: -1",
             ["campaign.cases"]),
    campaign("camp_cases_text", "cases a word", CAMPAIGN_QP, "cases: 100000", "cases: many",
             ["campaign.cases"]),
    campaign("camp_kind_unknown", "unknown campaign kind", CAMPAIGN_QP, "kind: qp",
             "kind: lottery", ["campaign.kind", "lottery"]),
    campaign("camp_range_inverted", "range [6, 1]", CAMPAIGN_QP, "n: [1, 6]", "n: [6, 1]",
             ["qp.n"]),
    campaign("camp_probability", "a probability above 1", CAMPAIGN_QP, "infeasible: 0.1",
             "infeasible: 1.5", ["qp.infeasible"]),
    campaign("camp_check_unknown", "unknown check", CAMPAIGN_QP, "checks: {kkt: 1.0e-6}",
             "checks: {vibes: 1}", ["campaign.checks.vibes"], at="checks:"),
    campaign("camp_vary_path", "vary on an unknown path", THEOREM1, "path: controller.N",
             "path: controller.horizon", ["vary", "'controller.horizon'"],
             at="controller.horizon"),
    campaign("camp_vary_distribution", "unknown distribution", THEOREM1,
             "distribution: {integer: {min: 2, max: 10}}",
             "distribution: {gaussian: {mean: 2}}", ["vary[0].distribution"],
             at="gaussian"),
    campaign("camp_base_bad", "a base scenario with a bad key", THEOREM1, "    N: 5",
             "    N: 5\n    horizon: 5", ["base.controller.horizon", "unknown key"],
             at="horizon: 5"),
    campaign("camp_spectral_negative", "negative spectral radius", THEOREM1,
             "spectral_radius: [0.5, 1.3]", "spectral_radius: [-1, 1.3]",
             ["random_system.spectral_radius"]),
]

# --- plotting ----------------------------------------------------------------------------------
SUMMARY_BAD_KIND = '{"kind": "hologram", "name": "x"}'
PLOT = [
    Case("plot_empty_dir", "an empty folder: fails and says so", ["e"], 1,
         ["e", "summary.json"], plot=True, setup=[make_dir("e")]),
    Case("plot_missing_dir", "a folder that does not exist", ["nowhere"], 2, ["nowhere"],
         plot=True),
    Case("plot_file_not_dir", "a file instead of a folder", ["f"], 2, ["f", "not a directory"],
         plot=True, setup=[make_file("f", "x")]),
    Case("plot_unknown_kind", "a summary of an unknown kind", ["d"], 1, ["hologram"],
         plot=True, setup=[make_dir("d", [("summary.json", SUMMARY_BAD_KIND)])]),
    Case("plot_corrupt_summary", "a summary.json that is not JSON", ["d"], 1,
         ["summary.json"], plot=True, setup=[make_dir("d", [("summary.json", "{not json")])]),
    Case("plot_missing_trace", "a closed-loop summary whose trace is missing", ["d"], 1,
         ["trace.csv"], plot=True,
         setup=[make_dir("d", [("summary.json", '{"kind": "closed_loop", "name": "x", '
                                                '"trace": "trace.csv", "scenario": {}}')])]),
]

# --- the Python API ----------------------------------------------------------------------------
def py(cid, what, code, exc, msg, text=None, at=None, setup=()):
    return Case(cid, what, python=code, exc=exc, msg=list(msg), text=text, at=at,
                setup=list(setup))


MPC = ("m = trackmpc.LinearModel(np.array([[1., 1], [0, 1]]), np.array([[0., 0.5], [1, 0.5]]),"
       " np.array([[1., 0]]))\n"
       "z = trackmpc.Constraints(np.array([-5., -5]), np.array([5., 5]),"
       " np.array([-.3, -.3]), np.array([.3, .3]))\n"
       "c = trackmpc.MpcForTracking(m, z)\n")
PYTHON = [
    py("py_dense_qp_negative", "DenseQp(-1): a ValueError naming n, not MemoryError",
       "trackmpc.DenseQp(-1)", "ValueError", ["n", "-1"]),
    py("py_dense_qp_negative_rows", "DenseQp(2, -3)", "trackmpc.DenseQp(2, -3)",
       "ValueError", ["-3"]),
    py("py_control_row_vector", "a (1, 2)-shaped x: a clear error naming x and the shapes",
       MPC + "c.control(np.array([[0.1, 0.2]]), np.array([1.0]))", "ValueError",
       ["x", "(1, 2)"]),
    py("py_control_matrix", "a (2, 2)-shaped x", MPC +
       "c.control(np.eye(2), np.array([1.0]))", "ValueError", ["x", "(2, 2)"]),
    py("py_control_d_hat_row", "a (1, 1, 2)-shaped d_hat", MPC +
       "c.control(np.zeros(2), np.array([1.0]), np.zeros((1, 1, 2)))", "ValueError",
       ["d_hat", "(1, 1, 2)"]),
    py("py_primitive_before_solve", "MotionPrimitive().position before solve: error, not NaN",
       "trackmpc.MotionPrimitive().position(0.5)", "Error", ["generate"]),
    py("py_primitive_cost_before_solve", "MotionPrimitive().cost before solve",
       "trackmpc.MotionPrimitive().cost", "Error", ["generate"]),
    py("py_waypoints_before_solve", "WaypointSolver trajectory before solve",
       "trackmpc.WaypointSolver(4, 2).trajectory", "Error", ["solve"]),
    py("py_waypoints_energy_before_solve", "WaypointSolver energy before solve",
       "trackmpc.WaypointSolver(4, 2).energy()", "Error", ["solve"]),
    py("py_load_scenario_missing", "load_scenario on a missing file",
       "trackmpc.load_scenario('missing.yaml')", "ParseError", ["missing.yaml", "cannot open"]),
    py("py_load_scenario_directory", "load_scenario on a folder",
       "trackmpc.load_scenario('d')", "ParseError", ["d", "is a directory"],
       setup=[make_dir("d")]),
    py("py_parse_scenario_bad", "parse_scenario on a bad text",
       "trackmpc.parse_scenario(open('in.yaml').read(), 'in.yaml')", "ParseError",
       ["controller.horizon", "unknown key"],
       text=(EXAMPLES / FIG2).read_text().replace("  N: 3\n", "  N: 3\n  horizon: 1\n"),
       at="horizon: 1"),
    py("py_load_plan_bad", "load_plan on a bad plan file", "trackmpc.load_plan('in.yaml')",
       "ParseError", ["vehicle.f_min", ">= 0"],
       text=(EXAMPLES / PRIMITIVE).read_text().replace("f_min: 5", "f_min: -5"), at="f_min"),
    py("py_run_plan_tiny_duration", "run_plan with duration 1e-12 (killed the interpreter)",
       "trackmpc.run_plan(trackmpc.load_plan('in.yaml'), 'out/p')", "ParseError",
       ["replanning.duration"],
       text=(EXAMPLES / REPLANNING).read_text().replace("  duration: 4", "  duration: 1.0e-12"),
       at="duration: 1.0e-12"),
    py("py_linear_model_shapes", "LinearModel with B of the wrong rows",
       "trackmpc.LinearModel(np.eye(2), np.ones((3, 1)), np.eye(2))", "Error", ["B"]),
    py("py_linear_model_nan", "LinearModel with NaN in A",
       "trackmpc.LinearModel(np.array([[np.nan]]), np.ones((1, 1)), np.eye(1))", "Error",
       ["A"]),
    py("py_constraints_lengths", "box of mismatched lengths",
       "z = trackmpc.Constraints(np.array([-1., -1]), np.array([1.]), np.array([-1.]),"
       " np.array([1.]))\nz.validate(2, 1)", "Error", ["x_max"]),
    py("py_lqr_indefinite", "lqr with an indefinite Q",
       "trackmpc.lqr(np.eye(2), np.ones((2, 1)), -np.eye(2), np.eye(1))", "Error", ["Q"]),
    py("py_mpc_horizon_zero", "MpcForTracking with N = 0",
       MPC.replace("c = trackmpc.MpcForTracking(m, z)\n", "") +
       "s = trackmpc.MpcForTrackingSettings(); s.horizon = 0\n"
       "trackmpc.MpcForTracking(m, z, s)", "Error", ["horizon"]),
    py("py_mpc_horizon_huge", "MpcForTracking with N = 1e6: refused at once with the memory",
       MPC.replace("c = trackmpc.MpcForTracking(m, z)\n", "") +
       "s = trackmpc.MpcForTrackingSettings(); s.horizon = 1000000\n"
       "trackmpc.MpcForTracking(m, z, s)", "Error", ["horizon", "GB"]),
    py("py_run_scenario_out_is_file", "run_scenario into a path below a file",
       "trackmpc.run_scenario(trackmpc.load_scenario(str(EXAMPLES / 'fig2_mpc_for_tracking.yaml'"
       ")), 'f/x')", "Error", ["f/x"], setup=[make_file("f")]),
]

CASES = CLI + OUTPUT + SCENARIO + PLAN + CAMPAIGN + PLOT + PYTHON
