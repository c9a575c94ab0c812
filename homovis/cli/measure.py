"""``homovis measure TARGET_IMAGE CURRENT_IMAGE``: the front end on two image files."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from homovis.cli.boundary import (
    EXIT_CODES,
    VALIDATE_HELP,
    checked_output_file,
    exit_codes_epilog,
    figure_formats,
)
from homovis.cli.camera_options import add_camera_options, camera_of, strict
from homovis.core.validation import InputError
from homovis.images.pair import DEFAULT_RATIO, checked_options, detectors, measure_images
from homovis.images.sources import read_image


def add_parser(commands) -> None:
    """Add ``homovis measure`` to the subcommands.

    Parameters
    ----------
    commands : argparse subparsers
    """
    parser = commands.add_parser(
        "measure",
        help="measure h13, h33, phi and phi_t between two images",
        description="Features, matches, the dominant plane, epipoles and angles from two "
        "images of the same size (homovis.images.pair.measure_images).",
        epilog=exit_codes_epilog("measure"),
    )
    parser.add_argument("target", type=Path, metavar="TARGET_IMAGE")
    parser.add_argument("current", type=Path, metavar="CURRENT_IMAGE")
    add_camera_options(parser)
    parser.add_argument(
        "--detector", choices=detectors(), default="sift", help="feature detector (sift)"
    )
    parser.add_argument(
        "--ratio",
        type=float,
        default=DEFAULT_RATIO,
        help=f"Lowe's ratio, in [0, 1] ({DEFAULT_RATIO})",
    )
    parser.add_argument(
        "--no-align",
        action="store_true",
        help="H from the matches alone, not refined on the images (homovis.images.plane_alignment)",
    )
    parser.add_argument("--json", type=Path, metavar="FILE", help="write the record as JSON")
    parser.add_argument("--plot", type=Path, metavar="FILE", help="draw the matches (PNG)")
    parser.add_argument("--validate", action="store_true", help=VALIDATE_HELP)


def run(arguments: argparse.Namespace) -> dict:
    """``homovis measure``: the front end on two image files; prints the measurement and writes
    its record and figure if asked.

    Parameters
    ----------
    arguments : argparse.Namespace

    Returns
    -------
    dict
        The record (``PairMeasurement.record``).
    """
    checked_output_file("--json", arguments.json)
    checked_output_file("--plot", arguments.plot, figure_formats())
    camera = camera_of(arguments)
    target, current = read_image(arguments.target), read_image(arguments.current)
    if target.shape[:2] != current.shape[:2]:
        raise InputError(
            f"the images must have the same size, got {target.shape[1]} x {target.shape[0]} and "
            f"{current.shape[1]} x {current.shape[0]} px"
        )
    target, current = camera.ideal(target), camera.ideal(current)
    alpha_x, point = camera.alpha_x, camera.principal_point
    checked_options(target.shape, alpha_x, point, arguments.ratio)
    if arguments.validate:
        print(f"valid: two {target.shape[1]} x {target.shape[0]} px images")
        return {}
    result = measure_images(
        target,
        current,
        alpha_x,
        point,
        arguments.detector,
        arguments.ratio,
        align=not arguments.no_align,
    )
    if min(result.matches.features) < 2:
        raise InputError(
            f"no features to match: {result.matches.features[0]} in the target image, "
            f"{result.matches.features[1]} in the current one (blank images?)"
        )
    record = {**result.record(), **camera.record()}
    print(
        f"status {record['status']}: h13 = {record['h13']:.3f} px, h33 = {record['h33']:.5f}, "
        f"phi = {record['phi_deg']:.3f} deg, phi_t = {record['phi_t_deg']:.3f} deg; matches: "
        f"{record['plane_matches']} plane, {record['parallax_matches']} parallax, "
        f"{record['rejected_matches']} rejected; H fitted to {record['aligned_corners']} aligned "
        "corners"
    )
    if arguments.json:
        arguments.json.write_text(json.dumps(strict(record), indent=2, allow_nan=False) + "\n")
    if arguments.plot:
        from homovis.figures.matches import matches_figure

        matches_figure(target, current, result).savefig(arguments.plot, dpi=110)
    return record


def exit_code(record: dict) -> int:
    """The exit code of ``homovis measure`` for its record (``EXIT_CODES["measure"]``).

    Parameters
    ----------
    record : dict
        ``PairMeasurement.record()``.

    Returns
    -------
    int
        0 for a valid measurement, 4 when phi_t was not measured, 3 when there is no usable H.
    """
    codes = EXIT_CODES["measure"]
    if not record:  # --validate: nothing measured
        return codes["valid measurement"]
    if record["status"] == "ok":
        return codes["valid measurement"]
    if record["status"] == "phi_t_held":
        return codes["H, h13, h33 and phi measured, phi_t not (no parallax)"]
    return codes["no valid measurement (no usable H)"]
