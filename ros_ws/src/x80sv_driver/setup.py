import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'x80sv_driver'


def data_dir(folder):
    """Install every file of a package folder (config, worlds, scenarios) under share/."""
    files = [f for f in glob(os.path.join(folder, '**', '*'), recursive=True) if os.path.isfile(f)]
    by_dir = {}
    for f in files:
        by_dir.setdefault(os.path.join('share', package_name, os.path.dirname(f)), []).append(f)
    return sorted(by_dir.items())


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ]
    + data_dir('config')
    + data_dir('worlds')
    + data_dir('scenarios')
    + data_dir('node_specs'),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Adaptive navigation maintainers',
    maintainer_email='maintainers@adaptive-nav.invalid',
    description=open('package.xml').read().split('<description>')[1].split('</description>')[0],
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'x80sv_driver_node = x80sv_driver.nodes.x80sv_driver_node:main',
            'x80sv_emulator = x80sv_driver.emulator:main',
        ],
    },
)
