"""quadsim.Config: the command line's keys, defaults and one-line messages. Every bad
input class raises ConfigError (a ValueError) whose message is the simulate binary's
for the same input, without the location prefix (file:line or --set k=v) where the
Python input has no location."""
import math
import pickle

import numpy as np
import pytest

import quadsim
from conftest import SOURCE_DIR, cli_message, run_simulate


def test_defaults_are_the_paper_file_and_every_cli_key():
    paper = quadsim.Config(SOURCE_DIR / "experiments/configs/paper.toml")
    assert quadsim.Config() == paper
    code, out, _ = run_simulate("--list-keys")
    assert code == 0
    cli_names = [line.split()[0] for line in out.splitlines()]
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
