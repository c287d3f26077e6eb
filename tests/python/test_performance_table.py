"""bench/performance_table.py --from-json prints the performance tables of docs/performance.md §17 from
measured values: the medians, the ratios (medians of the per-round ratios) and the
judgements of the issue's limits. A synthetic file of three rounds, whose per-round
ratios differ from the ratios of the medians, is checked against figures worked out
here by hand; the rows of RHS times cover every reaching law the engine has."""
import json
import subprocess
import sys

import quadsim
from conftest import SOURCE_DIR

MS, NS = 1e-3, 1e-9
INTEGRATORS = ("rk45", "rk4", "cvode_bdf", "cvode_adams")
ACTUATORS = ("ideal", "saturated", "dc_motor")


def reaching_laws():
    """The engine's reaching laws, in its order (that of the benchmark's index)."""
    info = next(k for k in quadsim.list_keys() if k.name == "controller.reaching_law")
    assert info.type.startswith("one of "), info.type
    return info.type[len("one of "):].split(", ")


def rounds(*cpu, wall_extra=0.0):
    """(wall, CPU) per round: the table judges the CPU time."""
    return [[c + wall_extra, c] for c in cpu]


def dump(laws):
    e = {}
    for i in range(len(laws)):
        for j in range(len(ACTUATORS)):
            e[f"BM_ClosedLoopRhs/reaching_law:{i}/actuator:{j}"] = rounds(*[(100 + 10 * i + j) * NS] * 3)
    # The RHS: medians 120 ns (engine) and 118 ns (hand-written), 1.02x; the per-round
    # ratios 1.2, 1.0 and 1.0 make it 1.00x.
    e["BM_ClosedLoopRhs/reaching_law:0/actuator:0"] = rounds(120 * NS, 118 * NS, 150 * NS)
    e["BM_ClosedLoopRhsAlongRun"] = rounds(*[140 * NS] * 3)
    for name, ms in (("rk45", 4.0), ("rk4", 12.0), ("cvode_bdf", 16.0), ("cvode_adams", 12.0)):
        e[f"BM_PaperScenario/{name}"] = rounds(*[ms * MS] * 3)
    e["BM_PaperScenario/rk45"] = rounds(4.0 * MS, 5.0 * MS, 4.4 * MS)
    # Event mode against tanh: rk4's per-round ratios 3.0, 3.0 and 3.3 (median 3.00x; the
    # ratio of the medians would be 3.3x); rk45's 1.5, 2.0 and 1.9 (1.90x).
    e["BM_PaperSwitching/event_rk4"], e["BM_PaperSwitching/tanh1e-3_rk4"] = (
        rounds(30 * MS, 45 * MS, 33 * MS), rounds(10 * MS, 15 * MS, 10 * MS))
    e["BM_PaperSwitching/event_rk45"], e["BM_PaperSwitching/tanh1e-3_rk45"] = (
        rounds(15 * MS, 20 * MS, 19 * MS), rounds(10 * MS, 10 * MS, 10 * MS))
    e["BM_CvodeBdfJacobian/stiff_dc_motor_difference_quotient"] = rounds(*[94 * MS] * 3)
    e["BM_CvodeBdfJacobian/stiff_dc_motor_analytic"] = rounds(*[90 * MS] * 3)
    # Writing at rk45: per-round shares +30 %, +10 % and +25 % (median +25.0 %); the bare
    # calls +20 %, +4 % and +13.6 % (+13.6 %). At cvode_bdf +9.4 % and +8.1 %.
    e["BM_PaperScenarioOutput/hdf5"] = rounds(5.2 * MS, 5.5 * MS, 5.5 * MS)
    e["BM_PaperScenarioOutput/bare_hdf5"] = rounds(4.8 * MS, 5.2 * MS, 5.0 * MS)
    e["BM_PaperScenarioOutput/discarded"] = rounds(4.2 * MS, 5.1 * MS, 4.6 * MS)
    e["BM_PaperScenarioOutput/hdf5_cvode_bdf"] = rounds(*[17.5 * MS] * 3)
    e["BM_PaperScenarioOutput/bare_hdf5_cvode_bdf"] = rounds(*[17.3 * MS] * 3)
    h = {"BM_ClosedLoopRhs/reaching_law:0/actuator:0": rounds(100 * NS, 118 * NS, 150 * NS),
         "BM_ClosedLoopRhsAlongRun": rounds(*[175 * NS] * 3)}
    for name, ms in (("rk45", 5.0), ("rk4", 15.0), ("cvode_bdf", 33.0)):
        h[f"BM_PaperScenario/{name}"] = rounds(*[ms * MS] * 3)
    counters = {}
    for name, n in (("rk45", 25000), ("rk4", 80000), ("cvode_bdf", 18000), ("cvode_adams", 18700)):
        counters[f"engine:BM_PaperScenario/{name}"] = {"rhs_evals": n}
        counters[f"hand:BM_PaperScenario/{name}"] = {"rhs_evals": n}
    mib = 2 ** 20
    process = {name: [[0.018, 0.017, 14 * mib]] * 3 for name in INTEGRATORS}
    process["scipy"] = [[0.75, 0.70, 58 * mib]] * 3
    return {"engine": e, "hand": h, "process": process, "rss": {"20.0": [10 * mib] * 3, "2000.0": [12 * mib] * 3},
            "counters": counters, "load_average": {"before": [0.5, 0.5, 0.5], "after": [1.0, 1.0, 1.0]},
            "rounds": 3, "clock": "cpu"}


def table(tmp_path, data):
    path = tmp_path / "measured.json"
    path.write_text(json.dumps(data))
    p = subprocess.run([sys.executable, str(SOURCE_DIR / "bench/performance_table.py"), "--from-json", str(path)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def row(text, start, containing=""):
    """The cells of the table row whose first cell starts with `start` (and that contains
    `containing`)."""
    lines = [l for l in text.splitlines() if l.startswith("| " + start) and containing in l]
    assert len(lines) == 1, (start, lines)
    return [c.strip() for c in lines[0].strip("|").split("|")]


def test_ratios_are_medians_of_the_per_round_ratios_and_limits_are_judged(tmp_path):
    laws = reaching_laws()
    out = table(tmp_path, dump(laws))
    rhs = row(out, "one closed-loop RHS")
    assert rhs[2].startswith("120 ns") and rhs[3] == "1.00x (118 ns)" and rhs[4] == "yes"
    assert row(out, "event mode / tanh eps 1e-3, rk4 ")[2:5] == ["3.00x", "-", "**no**"]
    assert row(out, "event mode / tanh eps 1e-3, rk45 ")[2:5] == ["1.90x", "-", "yes"]
    rk45 = row(out, "paper scenario in-process, rk45")
    assert rk45[0].endswith("(25.0k RHS; hand-written 25.0k)") and rk45[2].startswith("4.4 ms") and rk45[4] == "yes"
    assert row(out, "analytic Jacobian")[2] == f"{94 / 90:.3f}x"
    write = row(out, "writing the results, rk45")
    assert write[2:5] == ["+25.0 %", "bare HDF5 calls, the same file: +13.6 % (5.0 ms)", "**no**"]
    assert write[5] == "+10 % with bare calls: **no**"
    bdf = row(out, "writing the results, paper run at its defaults, cvode_bdf")
    assert bdf[2] == f"{(17.5 / 16 - 1) * 100:+.1f} %" and bdf[4] == "yes" and bdf[5].endswith("yes")
    assert row(out, "scipy whole process")[2] == f"{0.70 / 0.017:.1f}x"
    assert row(out, "peak RSS")[2:5] == ["1.20x", "-", "yes"]
    # Overhead: (run - evaluations x RHS time along the run) / run.
    overhead = row(out, "rk4 ", containing="80.0k")
    assert overhead[1] == f"12.0 ms, 80.0k, {(12e-3 - 80000 * 140e-9) / 12e-3 * 100:.0f} %"
    assert overhead[2] == f"15.0 ms, 80.0k, {(15e-3 - 80000 * 175e-9) / 15e-3 * 100:.0f} %"


def test_every_reaching_law_has_its_row_of_rhs_times(tmp_path):
    laws = reaching_laws()
    assert "super_twisting" in laws and len(laws) == 5
    out = table(tmp_path, dump(laws))
    for i, law in enumerate(laws[1:], start=1):
        assert row(out, f"{law} ")[1:] == [f"{100 + 10 * i + j} ns" for j in range(len(ACTUATORS))]
