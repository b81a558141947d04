"""mb_rig_common: the layer every node of the rig shares (topics, QoS, stamps, pacing, parameters, spin)."""
from pathlib import Path

from setuptools import find_packages, setup

package_name = 'mb_rig_common'
here = Path(__file__).parent
scripts = here / 'scripts'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # ros2 run finds executables in lib/<package>; these are sh launchers (see scripts/).
        ('lib/' + package_name,
         sorted(str(p.relative_to(here)) for p in scripts.iterdir()) if scripts.is_dir() else []),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='mb-rig maintainers',
    maintainer_email='maintainers@mb-rig.dev',
    description=('The ROS layer every node of the rig shares: topic names, QoS profiles, stamps, the progress '
                 '(pacing) protocol, parameter declaration, start-up and spin.'),
    license='Apache-2.0',
)
