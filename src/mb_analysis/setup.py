"""mb_analysis: damping, FRF, runout order spectra and friction curves (a library with no ROS) and their nodes."""
from pathlib import Path

from setuptools import find_packages, setup

package_name = 'mb_analysis'
here = Path(__file__).parent

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config',
         sorted(str(p.relative_to(here)) for p in (here / 'config').glob('*.yaml'))),
        # ros2 run finds executables in lib/<package>; these are sh launchers (see scripts/).
        ('lib/' + package_name, sorted(str(p.relative_to(here)) for p in (here / 'scripts').iterdir())),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='mb-rig maintainers',
    maintainer_email='maintainers@mb-rig.dev',
    description=('Log-decrement damping, FRF, runout order spectra and friction curves (a library with no ROS) '
                 'and their nodes.'),
    license='Apache-2.0',
)
