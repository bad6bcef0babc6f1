#!/usr/bin/env python3
"""Point the ROS 2 wheels' exported CMake targets at this venv's Python and numpy headers.

The PyPI ``ros-jazzy-*`` message wheels were built in a manylinux container, and their
``share/<pkg>/cmake/*.cmake`` exports name that container's include directories
(``/opt/python/cp311-cp311/...``). CMake refuses to configure an interface package against
targets whose include directories do not exist, so ``make build`` rewrites those two prefixes
in the venv, and nowhere else. Running it again changes nothing (the prefixes are gone).

Usage: ``fix_wheel_cmake_paths.py VENV``; prints how many files it rewrote; exit 2 on usage errors.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BAKED_PYTHON_INCLUDE = '/opt/python/cp311-cp311/include/python3.11'
BAKED_NUMPY_INCLUDE = '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include'


def venv_include_dirs(venv: Path) -> dict[str, str]:
    """The venv interpreter's own Python and numpy include directories, keyed by the baked path."""
    probe = 'import sysconfig, numpy; print(sysconfig.get_paths()[\'include\']); print(numpy.get_include())'
    out = subprocess.run(
        [str(venv / 'bin' / 'python'), '-c', probe], check=True, capture_output=True, text=True
    ).stdout.split('\n')
    return {BAKED_PYTHON_INCLUDE: out[0].strip(), BAKED_NUMPY_INCLUDE: out[1].strip()}


def rewrite(venv: Path) -> int:
    """Rewrite the baked prefixes in every ``*.cmake`` under ``venv/share``; returns files changed."""
    replacements = venv_include_dirs(venv)
    for target in replacements.values():
        if not Path(target).is_dir():
            raise FileNotFoundError(f'include directory {target} does not exist')
    changed = 0
    for path in sorted((venv / 'share').rglob('*.cmake')):
        text = path.read_text(encoding='utf-8')
        new = text
        for baked, actual in replacements.items():
            new = new.replace(baked, actual)
        if new != text:
            path.write_text(new, encoding='utf-8')
            changed += 1
    return changed


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not (Path(argv[0]) / 'bin' / 'python').exists():
        print('fix_wheel_cmake_paths: usage: fix_wheel_cmake_paths.py VENV (a virtual environment)', file=sys.stderr)
        return 2
    try:
        changed = rewrite(Path(argv[0]).resolve())
    except (OSError, subprocess.CalledProcessError) as exc:
        print(f'fix_wheel_cmake_paths: error: {exc}', file=sys.stderr)
        return 1
    print(f'fix_wheel_cmake_paths: {changed} CMake export file(s) pointed at this venv')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
