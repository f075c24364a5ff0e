"""Shared --out handling of the derivation scripts."""

from __future__ import annotations

import argparse  # noqa: F401  (OneLineParser is an argparse parser)
import pathlib
import sys

from numerics.support.arguments import OneLineParser, output_dir, output_file


def _dir(text: str) -> pathlib.Path:
    """A directory to write into, created and probed at parsing (before computing)."""
    return pathlib.Path(output_dir(text))


def parse_out(description: str, argv=None) -> pathlib.Path:
    ap = OneLineParser(description=description)
    ap.add_argument("--out", required=True, type=_dir, help="directory to write into")
    ns = ap.parse_args(argv)
    if not make_dir(ns.out):
        sys.exit(2)
    return ns.out


def make_dir(path: pathlib.Path, option: str = "--out") -> bool:
    """Create an output directory; on failure print the one-line error naming the option
    (the caller then exits with status 2)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        sys.stderr.write(f"error: argument {option}: cannot create {path}: "
                         f"{exc.strerror or exc}\n")
        return False
    return True


def write(path: pathlib.Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    print(f"wrote {path}")


def main_writing(description: str, filename: str, render, argv=None) -> int:
    """The whole ``main`` of a script that writes one LaTeX file from ``render()``."""
    out = parse_out(description, argv)
    write(out / filename, render())
    return 0


def module_parser(description: str, default_out) -> OneLineParser:
    """The parser of a script that generates a module: ``--out`` (default: the
    package's own file)."""
    ap = OneLineParser(description=description)
    ap.add_argument("--out", type=output_file(".py"), default=str(default_out),
                    help="the module to write (default: the package's own)")
    return ap


def write_module(path, text: str, what: str = "") -> None:
    """Write a generated module and say so (``what``: appended to the line)."""
    pathlib.Path(path).write_text(text)
    print(f"wrote {path}{what}")


def write_json_md_figure(out: pathlib.Path, name: str, data, render_md, figure) -> int:
    """Write NAME.json, NAME.md (``render_md(data)``) and, when matplotlib is installed
    (the [plot] extra), NAME.png (``figure(data, path)``); the whole tail of a ``main``."""
    import json

    write(out / f"{name}.json", json.dumps(data, indent=1))
    write(out / f"{name}.md", render_md(data))
    try:
        import matplotlib  # noqa: F401  (is the [plot] extra installed?)
    except ImportError:
        print(f"matplotlib is not installed: no {name}.png")
        return 0
    figure(data, out / f"{name}.png")
    print(f"wrote {out / (name + '.png')}")
    return 0
