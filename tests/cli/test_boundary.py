"""The command line's boundary: outputs checked before any work, negative numbers parsed as
numbers, headings printed wrapped, documented exit codes, a whole help line."""

from __future__ import annotations

import json
import re

import pytest

from homovis.cli.boundary import EXIT_CODES
from homovis.cli.main import build_parser, main

START = ["--start", "-5", "-15", "5", "--measurement", "exact"]


def _error(capsys) -> str:
    return capsys.readouterr().err.strip()


@pytest.mark.parametrize("option", ["--json", "--plot"])
def test_an_output_in_a_missing_folder_is_refused_before_the_run(
    option, tmp_path, capsys, monkeypatch
):
    import homovis.cli.main as cli

    runs = []
    monkeypatch.setattr(cli, "simulate", lambda *args, **kwargs: runs.append(args))
    target = tmp_path / "missing" / "out.png"
    assert main(["simulate", *START, "--duration", "100", option, str(target)]) == 2
    error = _error(capsys)
    assert len(error.splitlines()) == 1 and option in error and "missing" in error
    assert runs == []  # refused before the run, not after it


def test_a_plot_format_matplotlib_cannot_write_is_refused(tmp_path, capsys):
    assert main(["simulate", *START, "--duration", "1", "--plot", str(tmp_path / "x.xyz")]) == 2
    error = _error(capsys)
    assert "--plot" in error and ".xyz" in error and "png" in error


def test_reproduce_into_an_unwritable_place_is_refused(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert main(["reproduce", "--quick", "--out", str(blocker / "results")]) == 2
    assert "--out" in _error(capsys)


def test_measure_checks_its_outputs_before_reading_the_images(tmp_path, capsys):
    arguments = ["measure", "a.png", "b.png", "--json", str(tmp_path / "no" / "r.json")]
    assert main(arguments) == 2
    assert "--json" in _error(capsys)


def test_negative_numbers_in_scientific_notation_are_numbers(capsys):
    assert (
        main(
            ["simulate", "--start", "-1e1", "-15", "5", "--measurement", "exact", "--duration", "1"]
        )
        == 0
    )
    assert "error" not in capsys.readouterr().err


def test_the_final_heading_is_printed_and_recorded_wrapped(tmp_path, capsys):
    out = tmp_path / "run.json"
    arguments = ["simulate", "--start", "-5", "-15", "280", "--measurement", "exact"]
    assert main([*arguments, "--duration", "1", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    heading = float(printed.split("phi = ")[1].split(" deg")[0])
    record = json.loads(out.read_text())
    assert -180.0 < heading <= 180.0
    assert -180.0 < record["final_state"]["phi_deg"] <= 180.0
    assert -180.0 < record["start_state"]["phi_deg"] <= 180.0


def test_measure_exits_with_its_own_code_when_the_measurement_is_not_valid(tmp_path, capsys):
    import numpy as np
    from PIL import Image

    rng = np.random.default_rng(0)
    noise = (rng.random((120, 160)) * 255).astype(np.uint8)  # features, but no scene to match
    Image.fromarray(noise).save(tmp_path / "a.png")
    Image.fromarray(np.ascontiguousarray(noise[::-1])).save(tmp_path / "b.png")
    code = main(["measure", str(tmp_path / "a.png"), str(tmp_path / "b.png")])
    assert code == EXIT_CODES["measure"]["no valid measurement (no usable H)"], capsys.readouterr()


def test_every_subcommand_documents_its_exit_codes(capsys):
    commands = ("simulate", "reproduce", "measure", "track", "notebooks")
    assert set(EXIT_CODES) == set(commands)
    # track returns measure's code for its last frame: the same numbers, in the same order
    assert list(EXIT_CODES["track"].values()) == list(EXIT_CODES["measure"].values())
    for command in commands:
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        for meaning, code in EXIT_CODES[command].items():
            assert f"{code}: {meaning}" in text, (command, meaning)


def test_the_help_opens_with_a_whole_sentence():
    description = build_parser().description
    assert description.endswith(".") and "``" not in description


def test_the_reliability_page_lists_every_exit_code():
    from pathlib import Path

    page = (Path(__file__).resolve().parents[2] / "docs" / "reliability.md").read_text()
    for command, codes in EXIT_CODES.items():
        for meaning, code in codes.items():
            assert f"| `homovis {command}` | {code} | {meaning} |" in page


def _images(tmp_path):
    import numpy as np
    from PIL import Image

    noise = (np.random.default_rng(1).random((120, 160)) * 255).astype(np.uint8)
    Image.fromarray(noise).save(tmp_path / "a.png")
    Image.fromarray(noise).save(tmp_path / "b.png")
    return [str(tmp_path / "a.png"), str(tmp_path / "b.png")]


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--principal-point", "1e6", "1e6"], "principal_point must lie in the image"),
        (["--alpha-x", "1e9"], r"alpha_x must be in \[1.0, 100000.0\]"),
        (["--ratio", "1.5"], r"ratio must be in \[0.0, 1.0\]"),
    ],
)
def test_measure_refuses_a_camera_it_cannot_use_before_detecting(tmp_path, capsys, option, message):
    # the issue: --principal-point 1e6 1e6 gave status ok with h13 = 930 364 px
    assert main(["measure", *_images(tmp_path), *option]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and re.search(message, error), error


def test_the_issues_absurd_values_are_refused_in_one_line(capsys):
    common = ["simulate", "--start", "-5", "-15", "5", "--validate"]
    for extra, name in [
        (["--plane-points", "100000000"], "plane_points"),  # hung for minutes
        (["--focal-length", "1e9"], "focal_length_mm"),
        (["--gains", "1e9", "0.2"], "k13"),
        (["--latency", "100000"], "latency_frames"),
    ]:
        assert main([*common, *extra]) == 2
        assert name in capsys.readouterr().err


def test_validate_checks_without_running(tmp_path, capsys):
    assert main(["simulate", "--start", "-5", "-15", "5", "--duration", "1e5", "--validate"]) == 0
    assert capsys.readouterr().out.startswith("valid:")
    assert main(["measure", *_images(tmp_path), "--validate"]) == 0
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--validate"]) == 0
    assert not (tmp_path / "r").exists()  # nothing written
    assert main(["reproduce", "--controllers", "nobody", "--validate"]) == 2
    assert main(["notebooks", "--html", str(tmp_path / "site"), "--validate"]) == 0
