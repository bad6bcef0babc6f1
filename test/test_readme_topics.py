"""README's topic tables name every topic and service a node creates (the newcomer's complaint:
the altitude controller's `start_mission`, `stop_mission`, `altitude_controller/mission` were
missing). The topics are read from the node sources' create_publisher / create_subscription /
create_service calls with a literal name."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FRAME_PUBLISHER = ROOT / 'ros_ws' / 'src' / 'robot_common' / 'robot_common' / 'tf_publishing.py'
NODE_MODULES = sorted(p for p in ROOT.glob('ros_ws/src/*/*/nodes/*.py') if p.stem != '__init__')
CREATE = re.compile(
    r"create_(?:publisher|subscription|service)\(\s*[\w.]+(?:\s+if\s+[^,]+?\s+else\s+[\w.]+)?,"
    r"\s*'([^'{}]+)'"
)


def topics_of(source: str) -> list[str]:
    """Literal topic/service names of the create_* calls in ``source``."""
    return CREATE.findall(source)


def test_the_scan_finds_the_calls():
    src = (
        "self.create_publisher(Twist, 'cmd_vel', RELIABLE)\n"
        "self.create_subscription(TwistStamped if self.stamped else Twist, 'cmd_vel', cb, 10)\n"
        "self.create_service(Trigger, 'flattrim', self._srv)\n"
        "self.create_publisher(Range, f'ir_{index}', RELIABLE)\n"
    )
    assert topics_of(src) == ['cmd_vel', 'cmd_vel', 'flattrim']
    assert set(topics_of(FRAME_PUBLISHER.read_text(encoding='utf-8'))) == {'/tf', '/tf_static', 'robot_description'}


@pytest.mark.parametrize('module', NODE_MODULES, ids=lambda p: p.stem)
def test_readme_names_every_topic_of_the_node(module):
    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    source = module.read_text(encoding='utf-8')
    topics = topics_of(source)
    if 'FramePublisher(' in source:  # /tf, /tf_static, robot_description come from robot_common.tf_publishing
        topics += topics_of(FRAME_PUBLISHER.read_text(encoding='utf-8'))
    assert topics, f'{module.name}: no create_* call found (has the code moved?)'
    missing = sorted({t for t in topics if f'`{t}`' not in readme})
    assert not missing, f'README.md does not list {missing} of {module.relative_to(ROOT)}'
