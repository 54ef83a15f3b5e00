# The Python package `opac` (python/opac/), installed by catkin_python_setup()
# in CMakeLists.txt; catkin puts the generated opac.msg and opac.srv beside it.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=["opac"], package_dir={"": "python"}))
