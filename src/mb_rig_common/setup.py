"""The ament_python set-up of mb_rig_common; its name and description come from package.xml."""
import xml.etree.ElementTree as ET
from pathlib import Path

from setuptools import find_packages, setup

here = Path(__file__).parent
manifest = ET.parse(here / 'package.xml').getroot()
package_name = manifest.findtext('name')
scripts = here / 'scripts'
config = here / 'config'


def relative(paths) -> list[str]:
    return sorted(str(p.relative_to(here)) for p in paths)


setup(
    name=package_name,
    version=manifest.findtext('version'),
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed', 'fastdds_profiles.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', relative(config.glob('*.yaml'))),
        # ros2 run finds executables in lib/<package>; these are sh launchers (see scripts/).
        ('lib/' + package_name, relative(scripts.iterdir()) if scripts.is_dir() else []),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer=manifest.findtext('maintainer'),
    maintainer_email=manifest.find('maintainer').get('email'),
    description=' '.join(manifest.findtext('description').split()),
    license=manifest.findtext('license'),
)
