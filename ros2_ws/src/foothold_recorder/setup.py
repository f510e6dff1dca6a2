from setuptools import find_packages, setup

package_name = 'foothold_recorder'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Foothold developers',
    maintainer_email='foothold@example.com',
    description='Recorder node (JSON + MCAP per run) and MCAP bag player.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = foothold_recorder.recorder_node:main',
            'bag_player = foothold_recorder.bag_player_node:main',
            'viewer = foothold_recorder.viewer_node:main',
        ],
    },
)
