from setuptools import find_packages, setup

package_name = 'foothold_bringup'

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
    description='The collection graph (simulator, robot supervisor, recorder) in one process.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'collection_graph = foothold_bringup.composed_graph:main',
        ],
    },
)
