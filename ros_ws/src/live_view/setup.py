import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'live_view'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'launch'), sorted(glob(os.path.join('launch', '*launch.yaml')))),
        (os.path.join('share', package_name, 'node_specs'), sorted(glob(os.path.join('node_specs', '*.yaml')))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Adaptive navigation maintainers',
    maintainer_email='maintainers@adaptive-nav.invalid',
    description=open('package.xml').read().split('<description>')[1].split('</description>')[0],
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'foxglove_bridge = live_view.nodes.foxglove_bridge:main',
        ],
    },
)
