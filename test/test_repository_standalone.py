"""The repository stands alone (docs/architecture.md §5): a user who clones only it finds every file
that a tracked file names, and no tracked file names a path outside it.

Three kinds of violation, each with one line naming the file and the line:

* ``../shared`` (the reference material beside the working copy of the original authors);
* an absolute path of a machine (``/work/...``, ``/root/...``, ``/home/<user>/...``, ``/Users/...``,
  ``/mnt/...``); system paths (``/usr/bin/env``, ``/dev/null``, ``/tmp/<name>``, ``/proc``, ...) are
  fine;
* a repository path that does not exist: a relative Markdown link target (resolved from the file's
  folder), a backticked path starting with a tracked top-level folder (``ros_ws/src/x/y.py``,
  ``docs/z.md``; resolved from the root), and any ``docs/....md`` named in plain text.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path
from typing import Callable

import pytest

ROOT = Path(__file__).resolve().parents[1]
SELF = Path(__file__).resolve().relative_to(ROOT).as_posix()
BINARY_SUFFIXES = {'.bin', '.png', '.jpg', '.mcap', '.db3', '.pdf', '.gz', '.zip'}
#: Build and run outputs: named in docs, never tracked.
UNTRACKED_OUTPUTS = ('ros_ws/build', 'ros_ws/install', 'ros_ws/log', '.venv', 'bags')

OUTSIDE = re.compile(r'\.\./shared\b')
MACHINE_PATH = re.compile(r'(?<![\w.:/~-])/(?:work|root|home|Users|mnt|media)(?:/[\w.@+-]+)+')
MD_LINK = re.compile(r'\[[^\]\n]*\]\(([^)\s]+)(?:\s+"[^"]*")?\)')
BACKTICKED = re.compile(r'(?<!`)`([^`\s]+)`(?!`)|``([^`\s]+)``')
PLAIN_DOC = re.compile(r'(?<![\w./-])(docs/[\w./-]+\.md)\b')
PLACEHOLDER = re.compile(r'[<>{}*$?\[\]|]|\.\.\.|…')


def tracked_files() -> list[str]:
    """Paths of the tracked files, relative to the root (``git ls-files``)."""
    out = subprocess.run(['git', 'ls-files', '-z'], cwd=ROOT, check=True, capture_output=True).stdout
    return [p for p in out.decode().split('\0') if p]


def _clean(target: str) -> str:
    """A path as written minus anchors, pytest node ids, line numbers and trailing punctuation."""
    target = target.split('#', 1)[0].split('::', 1)[0]
    target = re.sub(r':\d+(?::\d+)?$', '', target)
    return target.rstrip('.,;:)')


def violations(path: str, text: str, exists: Callable[[str], bool], top_dirs: set[str]) -> list[str]:
    """Every violation in ``text`` (the content of the tracked file ``path``) as 'path:line: what'.

    ``exists(repo_relative_path)`` says whether a path exists in the repository; ``top_dirs`` are the
    tracked top-level folders that mark a backticked string as a repository path.
    """
    found = []
    folder = Path(path).parent
    for number, line in enumerate(text.splitlines(), 1):
        where = f'{path}:{number}'
        seen = set()  # targets of this line already checked (a link's target is also plain text)
        for m in OUTSIDE.finditer(line):
            found.append(f'{where}: names a path outside the repository: {m.group(0)}')
        for m in MACHINE_PATH.finditer(line):
            found.append(f'{where}: absolute path of a machine: {m.group(0)}')
        for m in MD_LINK.finditer(line):
            target = m.group(1)
            if re.match(r'^[a-z][a-z0-9+.-]*:', target) or target.startswith(('#', '/')):
                continue  # URL, mailto:, anchor; absolute paths are MACHINE_PATH's job
            target = _clean(target)
            seen.add(target)
            if not target or PLACEHOLDER.search(target):
                continue
            resolved = (folder / target).as_posix()
            normal = Path(resolved).as_posix()
            parts = []
            for part in normal.split('/'):
                if part == '..':
                    if not parts:
                        parts = None
                        break
                    parts.pop()
                elif part not in ('', '.'):
                    parts.append(part)
            if parts is None:
                found.append(f'{where}: link leaves the repository: {m.group(1)}')
            elif not exists('/'.join(parts)):
                found.append(f'{where}: link to a missing file: {m.group(1)}')
        candidates = [_clean(a or b) for a, b in BACKTICKED.findall(line)]
        candidates += [_clean(m.group(1)) for m in PLAIN_DOC.finditer(line)]
        for target in dict.fromkeys(candidates):
            if target in seen:
                continue
            head = target.split('/', 1)[0]
            if '/' not in target or head not in top_dirs or PLACEHOLDER.search(target):
                continue
            if target.startswith(UNTRACKED_OUTPUTS):
                continue
            # from the root, or from the file's folder or package (a package README's `test/...`)
            package = ['/'.join(path.split('/')[:3])] if path.startswith('ros_ws/src/') else []
            bases = ['', folder.as_posix()] + package
            if any(exists(f'{b}/{target}'.lstrip('/').rstrip('/')) for b in bases):
                continue
            found.append(f'{where}: names a repository path that does not exist: {target}')
    return found


def _repo_index(files: list[str]):
    paths = set(files)
    dirs = {'/'.join(p.split('/')[:i]) for p in files for i in range(1, p.count('/') + 1)}
    top = {p.split('/', 1)[0] for p in files if '/' in p}
    return (lambda p: p in paths or p in dirs), top


def test_no_tracked_file_points_outside_the_repository_or_to_a_missing_file():
    files = tracked_files()
    exists, top = _repo_index(files)
    found = []
    for path in files:
        if path == SELF or Path(path).suffix in BINARY_SUFFIXES or not (ROOT / path).is_file():
            continue
        try:
            text = (ROOT / path).read_text(encoding='utf-8')
        except UnicodeDecodeError:
            continue
        found += violations(path, text, exists, top)
    assert not found, 'the repository must stand alone:\n' + '\n'.join(found)


# The checker on a fixture: each kind of violation is caught, legitimate text is not.
FIXTURE_FILES = [
    'README.md',
    'docs/architecture.md',
    'docs/protocols/ardrone2.md',
    'ros_ws/src/nav_fsm/nav_fsm/navigator.py',
    'ros_ws/src/nav_fsm/README.md',
    'tools/demo.py',
]
SHARED = '..' + '/shared'  # split so that this file does not trip its own check


@pytest.mark.parametrize(
    'line, kind',
    [
        (f'see `{SHARED}/DESIGN.md` §3', 'outside the repository'),
        (f'facts: {SHARED}/reference/x80sv_protocol.md', 'outside the repository'),
        ("SEED = '/work/shared/seed/000.txt'", 'absolute path of a machine'),
        ('cache in /root/.cache/x', 'absolute path of a machine'),
        ('open /home/alice/notes.txt', 'absolute path of a machine'),
        ('[the design](docs/missing.md)', 'link to a missing file'),
        ('[up](../../outside.md)', 'link leaves the repository'),
        ('the node is `ros_ws/src/nav_fsm/nav_fsm/gone.py`', 'does not exist'),
        ('see docs/nowhere.md §2', 'does not exist'),
        ('see ``docs/nowhere_either.md``', 'does not exist'),
    ],
)
def test_the_check_catches_each_kind_of_violation(line, kind):
    exists, top = _repo_index(FIXTURE_FILES)
    found = violations('README.md', f'intro\n{line}\n', exists, top)
    assert len(found) == 1 and kind in found[0] and found[0].startswith('README.md:2:'), found


@pytest.mark.parametrize(
    'line',
    [
        '#!/usr/bin/env python3',
        'exec 2>/dev/null; flock /tmp/adaptive_nav_colcon.lock make',
        'read /proc/self/status and /sys/class/net',
        'see https://github.com/ros2/rosbag2/blob/rolling/home/work/x.md and [site](https://example.org/a.md)',
        'topics `/ardrone/cmd_vel`, `/x80sv/odom` and `/diagnostics`',
        '[the design](docs/architecture.md#3-ros-interfaces), [protocols](docs/protocols/)',
        'the navigator `ros_ws/src/nav_fsm/nav_fsm/navigator.py` (docs/architecture.md §3.2)',
        '`ros_ws/src/<pkg>/README.md`, `ros_ws/src/*/benchmarks/bench_*.py`, `docs/...`',
        'test id `tools/demo.py::main` and `ros_ws/src/nav_fsm/README.md:12`',
        'outputs under `ros_ws/install/` and `bags/demo_2026/`',
        'package-relative `robot_common/config/x80sv.yaml`, module `quad_sim.world`',
        '~/work/notes and C:/work/x are not this machine; a/home/b is a relative path',
    ],
)
def test_the_check_leaves_legitimate_text_alone(line):
    exists, top = _repo_index(FIXTURE_FILES)
    assert violations('README.md', line, exists, top) == []


def test_package_readmes_name_package_relative_paths():
    exists, top = _repo_index(FIXTURE_FILES + ['ros_ws/src/nav_fsm/test/test_nav.py', 'test/ros_harness.py'])
    assert violations('ros_ws/src/nav_fsm/README.md', 'see `test/test_nav.py`', exists, top) == []
    assert len(violations('ros_ws/src/nav_fsm/README.md', 'see `test/test_gone.py`', exists, top)) == 1


def test_links_resolve_from_the_folder_of_the_file():
    exists, top = _repo_index(FIXTURE_FILES)
    assert violations('docs/architecture.md', '[a](protocols/ardrone2.md) [b](../README.md)', exists, top) == []
    assert len(violations('docs/architecture.md', '[a](docs/protocols/ardrone2.md)', exists, top)) == 1
