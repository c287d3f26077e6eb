"""examples/notebooks/getting_started.ipynb: kept in the repository without outputs, and
executed whole by a Jupyter kernel (nbclient) in a fresh folder, where it prints its
comparison, draws its figures and writes its file."""
import nbclient
import nbformat

from conftest import SOURCE_DIR

NOTEBOOK = SOURCE_DIR / "examples" / "notebooks" / "getting_started.ipynb"


def code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def text_of(cell):
    """The text and HTML a cell printed or displayed."""
    out = []
    for o in cell.outputs:
        if o.output_type == "stream":
            out.append(o.text)
        elif o.output_type in ("execute_result", "display_data"):
            out.append(o.data.get("text/plain", "") + o.data.get("text/html", ""))
    return "".join(out)


def test_the_notebook_is_stored_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert code_cells(nb)
    for cell in code_cells(nb):
        assert cell.outputs == [] and cell.execution_count is None, cell.source[:60]


def test_the_notebook_runs(tmp_path, monkeypatch):
    # The kernel's own backend, inline, as in Jupyter (the Python tests run with Agg);
    # no debugger warnings about frozen modules on the test's stderr.
    monkeypatch.delenv("MPLBACKEND", raising=False)
    monkeypatch.setenv("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, with the cell and its traceback, on an error
    cells = code_cells(nb)
    errors = [o for c in cells for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    by_source = {c.source.splitlines()[0]: c for c in cells}
    simulate = text_of(by_source["run = quadsim.simulate(cfg, {\"controller.epsilon\": 0.02})"])
    assert "<quadsim.Run 'run': ok, 1001 samples, t = 0 .. 10 s" in simulate and "RMS |e| on [5, 10] s:" in simulate
    comparison = text_of(by_source["laws = [\"nominal\", \"adaptive_integral\"]"])
    assert "nominal" in comparison and "adaptive_integral" in comparison and "TV U2 (N/s)" in comparison
    sweep = by_source["table = quadsim.sweep({"].outputs[-1].data["text/plain"].splitlines()
    assert "mean" in sweep[0] and len(sweep) == 6, sweep  # a header, the index names, 2 x 2 cells
    assert sweep[2].split()[:2] == ["adaptive_integral", "0.0"] and sweep[4].split()[:2] == ["nominal", "0.0"]
    images = [o for c in cells for o in c.outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the comparison's figure and the errors figure of plot_run.py
    assert {p.name for p in (tmp_path / "results/getting_started/figures").glob("*.png")} >= {
        "errors.png", "position.png", "controls.png"}
    assert (tmp_path / "results/getting_started/laws.h5").is_file()
    assert text_of(cells[-1]).strip().endswith("True")
