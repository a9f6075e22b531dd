"""The ``pfik`` command.

``pfik --version``; ``pfik scene list``; ``pfik scene validate FILE``;
``pfik scene show FILE|NAME --out scene.png``. Later commands (``ik``, ``plan``,
``sweep``, ``gui``) register themselves the same way: a function that adds a
sub-parser and sets ``func``.

Exit codes: 0 success, 1 a well-formed request whose answer is "no" (e.g. a
goal not reached), 2 bad input. Bad input prints one line on stderr, never a
traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from pfik._version import __version__

__all__ = ["main"]


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, not usage + message
        raise UsageError(f"{self.prog}: {message}")


# -- pfik scene ---------------------------------------------------------------
def _scene_list(args: argparse.Namespace) -> int:
    from pfik.io import bundled_scenes, load_scene

    for name in bundled_scenes():
        scene = load_scene(name)
        outcome = scene.expected.reason if scene.expected else "?"
        print(f"{name:<12} {outcome:<21} {scene.description}")
    return 0


def _scene_validate(args: argparse.Namespace) -> int:
    from pfik.io import load_scene

    scene = load_scene(args.file)
    print(
        f"{args.file}: valid scene {scene.name!r}: {scene.chain.n_links} links, "
        f"{len(scene.obstacles)} obstacles, goal at {scene.goal.center.tolist()}"
    )
    return 0


def _scene_show(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from pfik.io import load_scene
    from pfik.viz.scene import scene_figure

    scene = load_scene(args.scene)
    out = Path(args.out)
    _check_writable(out, "--out")
    fig = scene_figure(scene)
    fig.savefig(out, dpi=args.dpi)
    print(
        f"{scene.name or args.scene}: {scene.chain.n_links} links (reach {scene.chain.reach:g}), "
        f"{len(scene.obstacles)} obstacles, goal {scene.goal.center.tolist()} "
        f"r={scene.goal.radius:g}; wrote {out}"
    )
    return 0


def _check_writable(path: Path, flag: str) -> None:
    if not path.parent.exists():
        raise UsageError(f"{flag}: folder {str(path.parent)!r} does not exist")


def _add_scene(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scene", help="list, validate and draw scenes")
    ssub = p.add_subparsers(dest="scene_command", required=True, parser_class=_Parser)
    p_list = ssub.add_parser("list", help="the bundled example scenes")
    p_list.set_defaults(func=_scene_list)
    p_val = ssub.add_parser("validate", help="check a scene file (exit 0 valid, 2 invalid)")
    p_val.add_argument("file", help="scene file (.toml or .json) or bundled name")
    p_val.set_defaults(func=_scene_validate)
    p_show = ssub.add_parser("show", help="draw a scene to a PNG")
    p_show.add_argument("scene", help="scene file or bundled name")
    p_show.add_argument("--out", default="scene.png", help="output image (default scene.png)")
    p_show.add_argument("--dpi", type=int, default=120, help="image resolution (default 120)")
    p_show.set_defaults(func=_scene_show)


#: Functions that add a sub-command; later modules append theirs here.
COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [_add_scene]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pfik",
        description="Collision-free motions for planar kinematic chains (particle-filter IK).",
    )
    parser.add_argument("--version", action="version", version=f"pfik {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pfik`` command; returns the exit code."""
    from pfik.scene import SceneError

    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except UsageError as err:
        print(str(err), file=sys.stderr)
        return 2
    except (SceneError, ValueError, OSError) as err:
        print(f"pfik: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pfik: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
