"""Command line: ``python -m derivation [--update | --check | --report] [--root DIR]``.

--update (default)  regenerate homovis/generated/ on disk
--check             regenerate in memory; exit 1 with a unified diff if the
                    checked-in files differ (the golden-file pattern)
--report            print every derived equation beside the printed one, with
                    its verdict; exit 0 (the verdicts are findings, not errors)
"""

from __future__ import annotations

import argparse
import difflib
import sys
import time
from pathlib import Path

from derivation.codegen import DERIVATION_DIR, GENERATED_PACKAGE, generate

REPOSITORY_ROOT = DERIVATION_DIR.parent


def stale_files(root: Path, files: dict[str, str]) -> list[str]:
    """Unified diffs of every generated file that differs from ``files``."""
    diffs = []
    on_disk = {
        p.relative_to(root).as_posix()
        for p in (root / GENERATED_PACKAGE).rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    for path in sorted(set(files) | on_disk):
        target = root / path
        old = target.read_text() if target.exists() else ""
        new = files.get(path, "")
        if old != new:
            diffs.append(
                "".join(
                    difflib.unified_diff(
                        old.splitlines(keepends=True),
                        new.splitlines(keepends=True),
                        fromfile=f"{path} (checked in)",
                        tofile=f"{path} (regenerated)",
                    )
                )
            )
    return diffs


def update(root: Path, files: dict[str, str]) -> None:
    package = root / GENERATED_PACKAGE
    package.mkdir(parents=True, exist_ok=True)
    for stale in package.rglob("*"):
        if stale.is_file() and "__pycache__" not in stale.parts:
            if stale.relative_to(root).as_posix() not in files:
                stale.unlink()
    for path, text in files.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        (root / path).write_text(text)


def report() -> None:
    """Derived equations of both models, then every comparison with the printed paper."""
    from derivation import linearization as lin
    from derivation.catalogue import comparisons
    from derivation.kinematics import MODELS

    for model in MODELS:
        h13_rate, h33_rate = lin.output_rates(model)
        print(f"== {model.name} model: {model.description}")
        print(f"   h13' = {h13_rate.subs(lin.pose_elimination(model)).simplify()}")
        print(f"   h33' = {h33_rate.subs(lin.pose_elimination(model)).simplify()}")
        print(f"   L    = {lin.decoupling_matrix(model).tolist()}")
        print(f"   det L = {lin.decoupling_determinant(model)}")
        print(f"   (11): {lin.singularity_condition(model)} != 0\n")
    print("== derived vs printed")
    for item in comparisons():
        which = f" [{item.model}]" if item.model else ""
        print(f"{item.key:24s} {item.title}{which}: {item.verdict}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m derivation",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--update", action="store_true", help="write the generated code (default)")
    mode.add_argument("--check", action="store_true", help="fail if the generated code is stale")
    mode.add_argument("--report", action="store_true", help="print derived vs printed equations")
    parser.add_argument(
        "--root",
        type=Path,
        default=REPOSITORY_ROOT,
        help="repository root holding homovis/generated (default: this checkout)",
    )
    args = parser.parse_args(argv)
    if args.report:
        report()
        return 0
    start = time.perf_counter()
    files = generate()
    if args.check:
        diffs = stale_files(args.root, files)
        if diffs:
            sys.stdout.write("".join(diffs))
            print(
                f"\n{len(diffs)} generated file(s) are stale: run `python -m derivation`.",
                file=sys.stderr,
            )
            return 1
        print(f"generated code is up to date ({len(files)} files)")
        return 0
    update(args.root, files)
    print(
        f"wrote {len(files)} files to {args.root / GENERATED_PACKAGE} "
        f"in {time.perf_counter() - start:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
