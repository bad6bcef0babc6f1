"""`make demo`: run the node graph scene by scene, record every scene to an MCAP bag under
bags/, print each bag's info, and exit 0 only if every scene did what it should.

Each scene runs on its own ROS domain (localhost discovery only), like a test, so the demo never
talks to other ROS graphs on the network. Scenes are added as the packages grow; see README.
"""

from __future__ import annotations

import abc
import argparse
import datetime
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'test'))
import ros_harness  # noqa: E402  (the launch-style process runner shared with the tests)

RUN = str(ROOT / 'run')


class Scene(abc.ABC):
    """One recorded run of part of the graph."""

    name = 'scene'
    description = ''

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.bag = out_dir / self.name

    @abc.abstractmethod
    def run(self, launch: ros_harness.Launcher) -> None:
        """Start the scene's processes and return when the scene is complete."""

    def after(self) -> list[str]:
        """Extra lines to print after the bag's info (plots written, figures measured)."""
        return []


class PublisherScene(Scene):
    name = 'message_types'
    description = 'a publisher of seven message types, recorded with mcap_bag record'

    def run(self, launch):
        pub = launch.run('mcap_bag', 'demo_publisher', params={'rate': 20.0, 'count': 60, 'wait_for_subscribers': 1})
        pub.wait_for_output('ready', timeout=30)
        code = pub.wait_for_exit(timeout=60)
        if code != 0:
            raise RuntimeError(f'demo_publisher exited {code}')


SCENES = [PublisherScene]


def run_scene(scene: Scene, env: dict) -> bool:
    launch = ros_harness.Launcher(env)
    recorder = launch.run('mcap_bag', 'record', '-a', '-o', str(scene.bag), label='recorder')
    ok = True
    try:
        recorder.wait_for_output('ready|Recording', timeout=30)
        scene.run(launch)
        time.sleep(0.5)  # let the last messages reach the recorder
    except Exception as exc:  # report the scene's failure with everything its processes printed
        print(f'scene {scene.name} FAILED: {exc}\n{launch.report()}', file=sys.stderr)
        ok = False
    codes = launch.shutdown_all()
    if ok and any(code != 0 for code in codes.values()):
        print(f'scene {scene.name}: unclean exits {codes}\n{launch.report()}', file=sys.stderr)
        ok = False
    return ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--out', default=None, help='output folder (default bags/demo_<timestamp>)')
    parser.add_argument('--only', nargs='*', default=None, help='scene names to run')
    args = parser.parse_args(argv)
    stamp = datetime.datetime.now().strftime('%Y_%m_%d-%H_%M_%S')
    out_dir = Path(args.out) if args.out else ROOT / 'bags' / f'demo_{stamp}'
    out_dir.mkdir(parents=True, exist_ok=False)
    lease = ros_harness.DomainLease()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RCUTILS_COLORIZED_OUTPUT='0')
    failures = []
    try:
        for scene_cls in SCENES:
            if args.only and scene_cls.name not in args.only:
                continue
            scene = scene_cls(out_dir)
            print(f'\n=== {scene.name}: {scene.description}', flush=True)
            started = time.monotonic()
            if not run_scene(scene, env):
                failures.append(scene.name)
                continue
            print(f'--- recorded {scene.bag.relative_to(ROOT) if scene.bag.is_relative_to(ROOT) else scene.bag} '
                  f'in {time.monotonic() - started:.1f} s', flush=True)
            subprocess.run([RUN, 'mcap_bag', 'info', str(scene.bag)], check=True, env=env)
            for line in scene.after():
                print(line)
    finally:
        lease.release()
    if failures:
        print(f'\ndemo: {len(failures)} scene(s) failed: {", ".join(failures)}', file=sys.stderr)
        return 1
    print(f'\ndemo: all scenes recorded under {out_dir}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
