from setuptools import find_packages, setup

package_name = 'foothold_supervisor'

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
    description='Robot supervisor node: places, commands and resets runs, calls the recorder.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'robot_supervisor = foothold_supervisor.robot_supervisor_node:main',
            'collection_graph = foothold_supervisor.collection_graph_node:main',
        ],
    },
)
