"""quadsim.Config: the command line's keys, defaults and one-line messages. Every bad
input class raises ConfigError (a ValueError) whose message is the simulate binary's
for the same input, without the location prefix (file:line or --set k=v) where the
Python input has no location."""
import math
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import quadsim
from conftest import SOURCE_DIR, cli_message, run_simulate


def test_defaults_are_the_paper_file_and_every_cli_key():
    paper = quadsim.Config(SOURCE_DIR / "experiments/configs/paper.toml")
    assert quadsim.Config() == paper
    code, out, _ = run_simulate("--list-keys")
    assert code == 0
    # a key's line starts with its name; a long type or default continues on indented lines
    cli_names = [line.split()[0] for line in out.splitlines() if not line.startswith(" ")]
    keys = quadsim.list_keys()
    assert [k.name for k in keys] == cli_names
    assert len(keys) == len(cli_names) > 72  # the 72 keys of the fixed scenario and the components'
    c = quadsim.Config()
    assert c["controller.epsilon"] == 0.01
    assert c["integrator.max_steps"] == 0  # the budget follows max_steps_per_second x t_final
    assert c["integrator.max_steps_per_second"] == 50000.0
    assert c["controller.reaching_law"] == "nominal"
    assert c["controller.c"] == [10.0, 10.0, 10.0, 2.0, 2.0, 2.0]
    assert c.to_toml() == quadsim.Config.from_toml(c.to_toml()).to_toml()
    by_name = {k.name: k for k in keys}
    assert by_name["controller.epsilon"].default == "0.01" and by_name["controller.epsilon"].type == "float"


def test_file_string_dict_and_set_agree():
    text = '[controller]\nreaching_law = "adaptive_integral"\nepsilon = 0.05\n[integrator]\nname = "rk45"\n'
    from_toml = quadsim.Config.from_toml(text)
    from_dict = quadsim.Config({"controller": {"reaching_law": "adaptive_integral", "epsilon": 0.05},
                                "integrator.name": "rk45"})
    by_set = quadsim.Config()
    by_set.set("controller.reaching_law", "adaptive_integral")
    by_set["controller.epsilon"] = np.float64(0.05)
    by_set.set("integrator.name", "rk45")
    assert from_toml == from_dict == by_set
    assert by_set.get("controller.epsilon") == 0.05
    d = by_set.to_dict()
    assert d["integrator"]["name"] == "rk45" and quadsim.Config(d) == by_set
    assert "# set controller.epsilon = 0.05" in by_set.source
    copied = pickle.loads(pickle.dumps(by_set))
    assert copied == by_set and copied.source == by_set.source
    arr = quadsim.Config({"controller": {"c": np.array([1, 2, 3, 4, 5, 6])}})
    assert arr["controller.c"] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


def test_set_is_checked_at_once_and_relations_at_validate():
    c = quadsim.Config()
    with pytest.raises(ValueError):
        c.set("controller.epsilon", -1.0)
    assert c["controller.epsilon"] == 0.01  # a failed set changes nothing
    c.set("controller.switching_mode", "event")  # consistent only once switching = sign
    with pytest.raises(quadsim.ConfigError):
        c.validate()
    c.set("controller.switching", "sign")
    c.validate()


# (key, Python value, the same value on the command line)
BAD_VALUES = [
    ("controller.epsilon", "abc", "abc"),                 # wrong type: string for a number
    ("controller.epsilon", True, "true"),                 # wrong type: boolean
    ("integrator.max_steps", 1.5, "1.5"),                 # wrong type: not an integer
    ("controller.c", [1.0, 2.0], "[1.0,2.0]"),           # wrong array length
    ("controller.k", [1, 2, 3, "x", 5, 6], '[1,2,3,"x",5,6]'),  # array element of the wrong type
    ("controller.switching", 3, "3"),                     # enum given a number
    ("controller.switching", "sgn", "sgn"),               # bad enum value
    ("integrator.name", "rk54", "rk54"),                  # bad enum value
    ("controller.epsilon", math.nan, "nan"),              # non-finite
    ("integrator.rtol", math.inf, "inf"),                 # non-finite
    ("scenario.initial_state", [0.0] * 11 + [math.inf], "[0,0,0,0,0,0,0,0,0,0,0,inf]"),
    ("integrator.rtol", 0.0, "0.0"),                      # non-positive
    ("integrator.atol", -1e-8, "-1e-8"),                  # non-positive
    ("controller.q0", -2, "-2"),                          # negative
    ("controler.epsilon", 0.1, "0.1"),                    # unknown section
    ("controller.epsilonn", 0.1, "0.1"),                  # unknown key
    ("vehicle.mass", 0.5, "0.5"),                         # unknown key
]


@pytest.mark.parametrize("key,value,literal", BAD_VALUES)
def test_bad_value_raises_the_cli_message(tmp_path, key, value, literal):
    arg = f"{key}={literal}"
    expected = cli_message("--set", arg, out=tmp_path / "x.h5")
    assert expected.startswith(f"--set {arg}: ")
    expected = expected[len(f"--set {arg}: "):]
    with pytest.raises(quadsim.ConfigError) as by_set:
        quadsim.Config().set(key, value)
    assert str(by_set.value) == expected
    section, name = key.split(".", 1)
    with pytest.raises(ValueError) as by_dict:
        quadsim.Config({section: {name: value}})
    assert str(by_dict.value) == expected
    assert not list(tmp_path.iterdir())


# (TOML file text, what the message must say): the file's message is the binary's, location included.
BAD_FILES = [
    ("[controler]\nepsilon = 0.1\n", "did you mean [controller]"),
    ("[integrator]\nrtool = 1e-8\n", "did you mean 'integrator.rtol'"),
    ("[controller]\nepsilon = \"wide\"\n", "expected a number"),
    ("[controller]\nswitching = \"sgn\"\n", "did you mean \"sign\""),
    ("[controller]\nepsilon = nan\n", "expected a finite number > 0"),
    ("[scenario]\nt_final = 1.0\noutput_dt = 2.0\n", "expected <= scenario.t_final"),
    ("[controller]\nswitching_mode = \"event\"\n", "set controller.switching = \"sign\""),
    ("[controller]\ntilt_max_deg = 95.0\n", "expected < 90"),
    ("[controller]\nepsilon = = 0.1\n", "TOML syntax error"),
    ("controller = 3\n", "'controller' must be a table"),
]


@pytest.mark.parametrize("text,says", BAD_FILES)
def test_bad_file_raises_the_cli_message(tmp_path, write_toml, text, says):
    path = write_toml(text)
    expected = cli_message(path, out=tmp_path / "x.h5")
    assert says in expected
    with pytest.raises(quadsim.ConfigError) as from_file:
        quadsim.Config(path)
    assert str(from_file.value) == expected
    # The same document as a string: the location names '<string>' instead of the file.
    with pytest.raises(ValueError) as from_string:
        quadsim.Config.from_toml(text)
    assert str(from_string.value) == expected.replace(str(path), "<string>")


def test_relations_from_dict_and_set_give_the_cli_message(tmp_path):
    expected = cli_message("--set", "scenario.output_dt=30.0", out=tmp_path / "x.h5")
    assert expected == "scenario.output_dt = 30.0: expected <= scenario.t_final = 20.0"
    with pytest.raises(ValueError) as e:
        quadsim.Config({"scenario": {"output_dt": 30.0}})
    assert str(e.value) == expected
    c = quadsim.Config()
    c.set("scenario.output_dt", 30.0)
    with pytest.raises(ValueError) as e:
        quadsim.simulate(c)
    assert str(e.value) == expected


def test_values_without_a_toml_form_and_unknown_keys():
    with pytest.raises(quadsim.ConfigError, match=r"controller.epsilon = None: expected a number"):
        quadsim.Config().set("controller.epsilon", None)
    with pytest.raises(quadsim.ConfigError, match=r"expected a string"):
        quadsim.Config({1: 2})
    with pytest.raises(KeyError):
        quadsim.Config()["controller.nothing"]
    with pytest.raises(ValueError, match="no such configuration file"):
        quadsim.Config("no/such/file.toml")
    with pytest.raises(TypeError):
        quadsim.Config(3.0)


# ---- the configuration layer's Python back end (docs/configuration.md §1) --------------

def _other_value(key, current):
    """A value of the key's type other than its default that passes its check."""
    if key.name == "metrics.window":
        return [1.5, 3.25]
    if key.type.startswith("one of "):
        choices = key.type[len("one of "):].split(", ")
        return next(c for c in choices if c != current)
    if key.type == "string":
        return "some/file.csv"
    if key.type == "integer":
        return current + 3
    if key.type == "float":
        return current * 1.3 + 0.1 if "> 0" in key.doc or current > 0 else current + 0.1
    values = list(current) or [0.0, 0.0, 0.0]
    return [v * 1.3 + 0.1 + 0.01 * i if v > 0 else v + 0.1 + 0.01 * i for i, v in enumerate(values)]


def _flatten(d, prefix=""):
    for k, v in d.items():
        name = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _flatten(v, name)
        else:
            yield name, v


def _kind_key(name):
    parts = name.split(".")
    if parts[0] == "reference" and parts[1] != "kind":
        return "reference.kind", parts[1]
    if parts[0] == "disturbance" and parts[2] != "kind":
        return f"disturbance.{parts[1]}.kind", parts[2]
    return None, None


def _table_file(folder, key_name):
    """A CSV file for a table's file key (Config.set reads it)."""
    path = folder / (key_name.replace(".", "_") + ".csv")
    if key_name.startswith("reference."):
        path.write_text("t,x,y,z\n0,0,0,0\n1,1,0,1\n2,2,0,1\n")
    else:
        path.write_text("t,d\n0,0\n1,0.5\n")
    return str(path)


def test_every_key_round_trips_through_python_objects(tmp_path):
    checked = 0
    for key in quadsim.list_keys():
        if key.alias:
            continue
        c = quadsim.Config()
        kind_key, kind = _kind_key(key.name)
        if kind_key:
            c.set(kind_key, kind)
        try:
            value = _table_file(tmp_path, key.name) if key.name.endswith(".table.file") else \
                _other_value(key, c.get(key.name))
            c.set(key.name, value)
        except quadsim.ConfigError:
            value = _other_value(key, c.get(key.name)) if key.type != "float" else c.get(key.name) + 0.1
            c.set(key.name, value)
        got = c.get(key.name)
        assert got == value, key.name
        # to_dict's nested values set back one by one (a lone component parameter need
        # not validate, e.g. a table without samples): the same configuration.
        rebuilt = quadsim.Config()
        for name, v in _flatten(c.to_dict()):
            rebuilt.set(name, v)
        assert rebuilt == c, key.name
        again = pickle.loads(pickle.dumps(c))
        assert again == c and again.get(key.name) == value, key.name
        checked += 1
    assert checked > 150


def test_a_dict_with_numpy_arrays_sets_the_scenario_of_the_toml_text():
    times = np.array([0.0, 4.0, 8.0, 12.0])
    from_dict = quadsim.Config({
        "reference": {"kind": "waypoints",
                      "waypoints": {"times": times, "x": np.array([0, 0, 2, 2]), "y": np.zeros(4),
                                    "z": np.array([0.0, 2.0, 2.0, 0.0])}},
        "disturbance": {"all": {"kind": "none"},
                        "x": {"kind": "sum_of_sines", "sum_of_sines": {"rms": np.float64(0.5), "seed": np.int64(7)}}},
        "controller.c[3]": 3,
    })
    text = """
[reference]
kind = "waypoints"
waypoints.times = [0.0, 4.0, 8.0, 12.0]
waypoints.x = [0, 0, 2, 2]
waypoints.y = [0.0, 0.0, 0.0, 0.0]
waypoints.z = [0.0, 2.0, 2.0, 0.0]
[disturbance]
all.kind = "none"
x.kind = "sum_of_sines"
x.sum_of_sines.rms = 0.5
x.sum_of_sines.seed = 7
[controller]
"c[3]" = 3
"""
    assert from_dict == quadsim.Config.from_toml(text)
    assert from_dict["reference.waypoints.times"] == [0.0, 4.0, 8.0, 12.0]
    assert from_dict["controller.c[3]"] == 3.0
    assert from_dict.to_dict()["reference"]["waypoints"]["x"] == [0.0, 0.0, 2.0, 2.0]


def test_a_key_wins_over_its_alias_in_any_order():
    # The dict's order is the user's: the particular wins all the same, as in a file.
    cfg = quadsim.Config({"disturbance": {"x": {"sinusoid": {"amplitude": 0.25}}},
                          "reference": {"helix": {"radius": 2.0}, "radius": 3.0},
                          "scenario": {"disturbance_amplitude": 1.5}})
    assert cfg["disturbance.x.sinusoid.amplitude"] == 0.25
    assert cfg["disturbance.y.sinusoid.amplitude"] == 1.5
    assert cfg["reference.helix.radius"] == 2.0


def test_set_of_a_table_file_reads_it(tmp_path):
    first, second = tmp_path / "first.csv", tmp_path / "second.csv"
    first.write_text("t,x,y,z\n0,0,0,0\n1,1,0,1\n2,2,0,1\n")
    second.write_text("t,x,y,z,yaw\n0,0,0,0,0\n2,0,1,1,0.5\n4,0,2,1,1\n")
    cfg = quadsim.Config()
    cfg.set("reference.kind", "table")  # no samples yet: only validate() asks for them
    cfg.set("reference.table.file", str(first))
    assert cfg["reference.table.t"] == [0.0, 1.0, 2.0]
    assert cfg["reference.table.x"] == [0.0, 1.0, 2.0]
    # Another file replaces the samples of the one before it.
    cfg.set("reference.table.file", str(second))
    assert cfg["reference.table.t"] == [0.0, 2.0, 4.0]
    assert cfg["reference.table.yaw"] == [0.0, 0.5, 1.0]
    assert cfg == quadsim.Config(str(_toml(tmp_path, f'[reference]\nkind = "table"\ntable.file = "{second}"\n')))
    with pytest.raises(quadsim.ConfigError, match="reference.table.file"):
        cfg.set("reference.table.file", str(tmp_path / "missing.csv"))
    # A disturbance table on one channel, through Config.set too.
    (tmp_path / "gust.csv").write_text("t,x\n0,0\n1,0.5\n2,0\n")
    cfg.set("disturbance.x.kind", "table")
    cfg.set("disturbance.x.table.file", str(tmp_path / "gust.csv"))
    assert cfg["disturbance.x.table.values"] == [0.0, 0.5, 0.0]


def _toml(folder, text):
    path = folder / "c.toml"
    path.write_text(text)
    return path


def test_cyclic_and_deep_values_are_refused_not_crashed():
    cyclic = []
    cyclic.append(cyclic)
    with pytest.raises(quadsim.ConfigError, match="contains itself"):
        quadsim.Config({"controller": {"c": cyclic}})
    looped = {}
    looped["controller"] = looped
    with pytest.raises(quadsim.ConfigError, match="contains itself"):
        quadsim.Config(looped)
    deep = [1.0]
    for _ in range(100000):
        deep = [deep]
    with pytest.raises(quadsim.ConfigError, match="nested more than"):
        quadsim.Config().set("controller.c", deep)


def test_the_key_table_of_the_docs_is_the_key_table():
    # docs/configuration.md §5 is scripts/key_table.py's output, row for row: a key's type,
    # default or meaning changed in the code and not in the table fails here.
    made = subprocess.run([sys.executable, str(SOURCE_DIR / "scripts/key_table.py")], check=True,
                          capture_output=True, text=True, env={**os.environ, "PYTHONPATH": os.path.dirname(quadsim.__file__)}).stdout
    doc = (SOURCE_DIR / "docs/configuration.md").read_text()
    start = doc.index("| key | type | default | meaning |")
    end = doc.find("\n\n", start)
    table = doc[start:] if end < 0 else doc[start:end]
    assert table.rstrip("\n").splitlines() == made.rstrip("\n").splitlines(), \
        "docs/configuration.md: the key table differs from scripts/key_table.py's (regenerate it)"
