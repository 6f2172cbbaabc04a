"""``python -m hydrosph.preprocess SCENE.py --params params.json --out case.h5``

SCENE.py defines ``build(params: dict)`` returning a :class:`Scene` and the physics dict
(``(scene, physics)``), or only the scene, in which case the physics is
``params["physics"]``. Bad input (any PreprocessError) prints one message to stderr and
exits with status 2; no case file is written. The summary is printed to stdout.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

from .errors import PreprocessError
from .scene import Scene


def _load_scene_module(path: str):
    if not os.path.isfile(path):
        raise PreprocessError("scene file does not exist", path)
    spec = importlib.util.spec_from_file_location("hydrosph_scene", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, "build", None)):
        raise PreprocessError("defines no build(params) function", path)
    return module


def run(scene_path: str, params: dict, out: str, picture: str | None = None):
    module = _load_scene_module(scene_path)
    result = module.build(params)
    if isinstance(result, tuple) and len(result) == 2:
        scene, physics = result
    else:
        scene, physics = result, params.get("physics")
    if not isinstance(scene, Scene):
        raise PreprocessError(
            f"build() must return a Scene, got {type(scene).__name__}", scene_path
        )
    if not isinstance(physics, dict):
        raise PreprocessError(
            "no physics: build() returns (scene, physics) or params.json has a 'physics' object",
            scene_path,
        )
    summary = scene.write_case(out, physics)
    if picture:
        scene.quicklook(picture)
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hydrosph.preprocess", description="Build case.h5 from a scene file."
    )
    ap.add_argument("scene", help="scene file defining build(params)")
    ap.add_argument("--params", help="JSON file of parameters passed to build()")
    ap.add_argument("--out", required=True, help="case file to write (e.g. case.h5)")
    ap.add_argument("--picture", help="also write a quick-look PNG (pyvista, off-screen)")
    ap.add_argument("--summary-json", help="also write the summary as JSON")
    args = ap.parse_args(argv)
    try:
        params = {}
        if args.params:
            try:
                with open(args.params, encoding="utf-8") as fh:
                    params = json.load(fh)
            except (OSError, json.JSONDecodeError) as err:
                raise PreprocessError(f"cannot read parameters: {err}", args.params) from None
        summary = run(args.scene, params, args.out, args.picture)
    except PreprocessError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(summary)
    if args.summary_json:
        with open(args.summary_json, "w", encoding="utf-8") as fh:
            json.dump(summary.to_dict(), fh, indent=2, default=float)
    return 0
