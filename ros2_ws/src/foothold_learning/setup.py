from setuptools import find_packages, setup

package_name = 'foothold_learning'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # The shipped reference models (foothold_learning.models.reference), found through
    # importlib.resources in a colcon install, a symlink install and a stock Jazzy install.
    package_data={package_name: ['reference_models/*.json', 'reference_models/*/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Foothold developers',
    maintainer_email='foothold@example.com',
    description='Offline learning: recordings to HDF5, SVR and CNN scorers, score maps, report.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'scorer = foothold_learning.scorer_node:main',
        ],
    },
)
