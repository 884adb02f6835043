"""The documented outputs: solution.json against the shipped JSON Schema (real files of
solve, shoot and a failed solve; sweep gaits in test_sweep.py), the validator itself,
docs/outputs.md covering every field and column, and the Python API of GaitResult."""

import json
import math

import numpy as np
import pytest
from conftest import ROOT, TABLE1

from slipcop_ocp.result import CSV_COLUMNS, SCHEMA_VERSION, ResultFileError, load_result
from slipcop_ocp.schema import solution_schema, validate

DOC = ROOT / "docs" / "outputs.md"


@pytest.fixture(scope="module")
def cli_outputs(tmp_path_factory):
    """solve (SLIP_COP mu = 1), shoot (SLIP) and a failed solve, through the CLI."""
    from slipcop_ocp.cli import main

    tmp = tmp_path_factory.mktemp("outputs")
    runs = {"solve": ["solve", str(TABLE1["slipcop_mu1"])],
            "shoot": ["shoot", str(TABLE1["slip"])],
            "failed": ["solve", str(TABLE1["slip"]), "--set", "solver.max_iter=1"]}
    codes = {name: main(argv + ["--out", str(tmp / name)]) for name, argv in runs.items()}
    assert codes == {"solve": 0, "shoot": 0, "failed": 1}
    return {name: tmp / name / "solution.json" for name in runs}


@pytest.mark.parametrize("name", ["solve", "shoot", "failed"])
def test_command_outputs_match_the_schema(cli_outputs, name):
    data = json.loads(cli_outputs[name].read_text())
    assert validate(data, solution_schema()) == []
    assert data["schema_version"] == SCHEMA_VERSION
    assert load_result(cli_outputs[name]).method == ("shooting" if name == "shoot"
                                                     else "collocation")


def test_the_validator_finds_what_is_wrong(cli_outputs):
    good = json.loads(cli_outputs["solve"].read_text())
    schema = solution_schema()
    cases = {
        "stiffness": ("abc", "$.stiffness: expected number or null"),
        "mu": (2, "$.mu: expected one of"),
        "phase_durations": ([0.1, 0.2], "$.phase_durations: 2 items < 3"),
        "stable": (1, "$.stable: expected boolean or null"),
        "iterations": (-1, "$.iterations: -1 < minimum 0"),
        "apex_speed": (0.0, "$.apex_speed: 0.0 <= exclusive minimum 0"),
        "judge_time_s": ("1 s", "$.judge_time_s: expected number or null"),
    }
    for key, (value, message) in cases.items():
        bad = dict(good, **{key: value})
        errors = validate(bad, schema)
        assert any(e.startswith(message) for e in errors), (key, errors)
    bad = dict(good)
    bad["verification"] = dict(good["verification"], passed="yes")
    assert validate(bad, schema) == ["$.verification.passed: expected boolean, got str "
                                     '"yes"']
    bad = dict(good, floquet_multipliers=[[1.0, 0.0], [2.0]])
    assert validate(bad, schema) == ["$.floquet_multipliers[1]: 1 items < 2"]
    # the optional judge time of the lead's GaitResult: a number or null
    assert validate(dict(good, judge_time_s=0.02), schema) == []
    assert validate(dict(good, judge_time_s=None), schema) == []
    assert validate(True, {"type": "integer"}) and validate(1.5, {"type": "integer"})
    assert validate(math.inf, {"type": "number"})
    with pytest.raises(ValueError, match="unsupported keywords"):
        validate(1, {"oneOf": []})


def test_unknown_schema_version_is_refused_on_load(cli_outputs, tmp_path):
    data = json.loads(cli_outputs["solve"].read_text())
    data["schema_version"] = SCHEMA_VERSION + 1
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ResultFileError, match=f"unknown schema version {SCHEMA_VERSION + 1}"):
        load_result(path)


def test_schema_is_package_data_and_the_docs_cover_it():
    from importlib import resources

    assert resources.files("slipcop_ocp").joinpath("schemas", "solution.schema.json").is_file()
    doc = DOC.read_text()
    for name in solution_schema()["properties"]:
        assert f"`{name}`" in doc, name
    for name in CSV_COLUMNS:
        assert f"`{name}`" in doc, name
    from slipcop_ocp.sweep import COLUMNS

    for name in COLUMNS:
        assert f"`{name}`" in doc, name
    assert "## branch.csv (slipcop-ocp continue)" in doc
    assert "Why a swing leg's COP columns are empty" in doc


# -- the Python API of a result ----------------------------------------------------------------

def test_repr_is_short_and_says_what_the_gait_is(table1_gaits):
    g = table1_gaits["slipcop_mu1"]
    text = repr(g)
    assert len(text) < 200 and "\n" not in text
    for part in ("collocation slip_cop", "mu=1", "converged", "k=11.61", "fd_apex=0.087",
                 "fd_touchdown=0.1881", "residual="):
        assert part in text, part
    assert "fd_apex" not in repr(table1_gaits["slip"])


def test_trajectory_columns_name_the_table(table1_gaits):
    g = table1_gaits["slipcop_mu1"]
    table = g.trajectory_table()  # unchanged for its callers
    cols = g.trajectory_columns()
    assert tuple(cols) == CSV_COLUMNS
    for i, name in enumerate(CSV_COLUMNS):
        np.testing.assert_array_equal(cols[name], table[:, i])
    # the swing leg has no COP: left COP empty in phase 1, right COP empty in phase 3
    assert np.all(np.isnan(cols["f_l"][cols["phase"] == 1]))
    assert np.all(np.isnan(cols["fd_r"][cols["phase"] == 3]))
    t, y = g.sample("y")
    np.testing.assert_array_equal(y, cols["y"])


def test_sample_of_an_unknown_column_lists_the_allowed(table1_gaits):
    with pytest.raises(ValueError) as err:
        table1_gaits["slip"].sample("bad")
    assert "'bad'" in str(err.value) and ", ".join(CSV_COLUMNS) in str(err.value)


def test_to_dataframe(table1_gaits):
    g = table1_gaits["slip"]
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            g.to_dataframe()
        return
    df = g.to_dataframe()
    assert tuple(df.columns) == CSV_COLUMNS and len(df) == len(g.trajectory_table())
