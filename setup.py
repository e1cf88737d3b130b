# Installed by catkin (catkin_python_setup); do not run directly.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

# The web pages and their vendored chart library ship with the package (an
# install space has no source tree to read them from).
setup(**generate_distutils_setup(packages=find_packages("src"), package_dir={"": "src"},
                                 package_data={"borfeo_web": ["static/*", "static/*/*", "static/*/*/*"]},
                                 include_package_data=True))
