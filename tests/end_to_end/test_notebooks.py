"""The notebooks: stored without outputs; each runs (small budget) and draws its figures."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.ipynb"))
EXPECTED = [
    "01_homography_model",
    "02_input_output_linearization",
    "03_desired_trajectories_and_paths",
    "04_image_noise",
    "05_calibration_and_plane",
    "06_lyapunov_and_singularity",
    "07_sampled_data_design",
    "08_controllers_compared",
    "09_wide_basin_design",
    "10_camera_offset_model",
    "11_real_images",
    "12_robustness_and_faults",
    "13_car_like_vehicles",
]
# What every notebook's first cell says (notebooks/README.md explains the structure).
OPENING = ("**Question.**", "**Covers.**", "**You will see**", "Full run")


def test_every_planned_notebook_exists():
    assert [p.stem for p in NOTEBOOKS] == EXPECTED


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, (
                f"{path.name}: clear outputs"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_opens_with_its_question_and_closes_with_try_it(path):
    notebook = nbformat.read(path, as_version=4)
    opening = notebook.cells[0]
    assert opening.cell_type == "markdown"
    text = " ".join(opening.source.split())  # line breaks as spaces
    missing = [part for part in OPENING if part not in text]
    assert not missing, f"{path.name}: the opening cell lacks {missing}"
    last = [cell for cell in notebook.cells if cell.cell_type == "markdown"][-1]
    assert last.source.startswith("## Try it"), f"{path.name}: no closing 'Try it' cell"


def _is_reading(output) -> bool:
    """Text that code printed or displayed (not a progress bar, not a figure's repr)."""
    if output.output_type == "stream":
        return output.name == "stdout" and bool(output.text.strip())
    data = output.get("data", {})
    if "image/png" in data:
        return False
    text = data.get("text/plain", "")
    return "text/markdown" in data or (bool(text) and not text.startswith("<Figure"))


def unread_figures(notebook) -> list[int]:
    """Cells with a figure that no computed text follows before the next figure."""
    unread, pending = [], None
    for index, cell in enumerate(notebook.cells):
        for output in cell.outputs if cell.cell_type == "code" else []:
            if "image/png" in output.get("data", {}):
                if pending is not None:
                    unread.append(pending)
                pending = index
            elif pending is not None and _is_reading(output):
                pending = None
    return unread + ([] if pending is None else [pending])


def test_a_figure_without_a_reading_is_found():
    figure = nbformat.v4.new_output(
        "display_data", data={"image/png": "", "text/plain": "<Figure>"}
    )
    text = nbformat.v4.new_output("stream", name="stdout", text="median 1.2 cm")
    bar = nbformat.v4.new_output("stream", name="stderr", text="100%|####|")
    cells = [
        nbformat.v4.new_code_cell(outputs=outputs) for outputs in ([figure], [bar], [figure, text])
    ]
    assert unread_figures(nbformat.v4.new_notebook(cells=cells)) == [0]
    cells[1].outputs = [text]
    assert unread_figures(nbformat.v4.new_notebook(cells=cells)) == []


def _figures(notebook) -> int:
    return sum(
        1
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if "image/png" in output.get("data", {})
    )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_draws_its_figures(path, monkeypatch):
    monkeypatch.setenv("HOMOVIS_NOTEBOOK_BUDGET", "small")
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    ).execute()
    errors = [
        o
        for c in notebook.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "error"
    ]
    assert not errors
    assert _figures(notebook) >= 1, f"{path.name} drew no figure"
    assert not unread_figures(notebook), (
        f"{path.name}: no computed reading after the figure of cells {unread_figures(notebook)}"
    )


def test_exporting_an_empty_directory_is_an_input_error(tmp_path):
    from homovis.cli.notebooks import export_html

    with pytest.raises(ValueError, match="no notebooks"):
        export_html(tmp_path / "site", notebooks_dir=tmp_path)


def test_try_it_runs_the_plain_values_under_the_small_budget():
    from homovis.figures.interactive import try_it

    calls = []
    try_it(lambda value=2.0: calls.append(value), True, value=(0.0, 5.0, 1.0))
    try_it(calls.append, True, otherwise=lambda: calls.append("fixed set"), value=(0.0, 1.0))
    assert calls == [2.0, "fixed set"]
