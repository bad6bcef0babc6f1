"""Interface packages on the PyPI route: tf2_msgs built from its definitions is wire-identical to
the stock Jazzy package, the overlay stays out of a stock workspace's package paths, and the
CMake-path fix of the wheels is idempotent."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
STOCK_TFMESSAGE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def _load_fixer():
    spec = importlib.util.spec_from_file_location('fix_wheel_cmake_paths', ROOT / 'tools' / 'fix_wheel_cmake_paths.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.ros
def test_tf_message_type_hash_is_the_stock_jazzy_hash(probe):
    from tf2_msgs.msg import TFMessage

    publisher = probe.publisher(TFMessage, '/tf', 100)
    infos = probe.node.get_publishers_info_by_topic('/tf')
    assert [i.topic_type for i in infos] == ['tf2_msgs/msg/TFMessage']
    assert str(infos[0].topic_type_hash) == STOCK_TFMESSAGE_HASH
    probe.node.destroy_publisher(publisher)


def test_overlay_is_outside_the_stock_workspace():
    # `cd ros_ws && colcon build` on a stock system must not find a second tf2_msgs.
    manifests = [
        p
        for p in (ROOT / 'ros_ws' / 'src').rglob('package.xml')
        if '<name>tf2_msgs</name>' in p.read_text(encoding='utf-8')
    ]
    assert manifests == []
    assert (ROOT / 'pypi_overlay' / 'tf2_msgs' / 'package.xml').is_file()


def test_cmake_path_fix_rewrites_baked_prefixes_once(tmp_path):
    fixer = _load_fixer()
    venv = tmp_path / 'venv'
    (venv / 'bin').mkdir(parents=True)
    os.symlink(sys.executable, venv / 'bin' / 'python')
    export = venv / 'share' / 'geometry_msgs' / 'cmake' / 'export_pyExport.cmake'
    export.parent.mkdir(parents=True)
    export.write_text(
        f'INTERFACE_INCLUDE_DIRECTORIES "{fixer.BAKED_PYTHON_INCLUDE};{fixer.BAKED_NUMPY_INCLUDE}"\n', encoding='utf-8'
    )
    untouched = venv / 'share' / 'other.cmake'
    untouched.write_text('set(X 1)\n', encoding='utf-8')

    assert fixer.rewrite(venv) == 1
    text = export.read_text(encoding='utf-8')
    assert '/opt/python' not in text
    includes = fixer.venv_include_dirs(venv)
    assert includes[fixer.BAKED_PYTHON_INCLUDE] in text and includes[fixer.BAKED_NUMPY_INCLUDE] in text
    assert fixer.rewrite(venv) == 0  # idempotent
    assert untouched.read_text(encoding='utf-8') == 'set(X 1)\n'


def test_cmake_path_fix_usage_error_exits_2(capsys):
    fixer = _load_fixer()
    assert fixer.main([]) == 2
    assert capsys.readouterr().err.startswith('fix_wheel_cmake_paths: usage:')


def test_the_built_venv_has_no_baked_paths_left():
    share = ROOT / '.venv' / 'share'
    assert share.is_dir(), 'make build creates .venv'
    leftovers = [p for p in share.rglob('*.cmake') if '/opt/python/' in p.read_text(encoding='utf-8', errors='replace')]
    assert leftovers == []
